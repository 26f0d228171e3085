// ctest: one-process, group=synthetic-face
// The sparse mesh (dense/sparse_triangulation.h): the Delaunay triangulation's empty circumcircles, and on
// the synthetic face (fixture: synthetic_pipeline.h) the open mouth and the frontal orientation.
#include <doctest/doctest.h>

#include <cstdio>
#include <random>
#include <vector>

#include "dense/sparse_triangulation.h"
#include "synthetic_pipeline.h"

using namespace dh;
using namespace dh::test;

TEST_CASE("Delaunay 2D: every circumcircle is empty") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 100);
  Eigen::MatrixX2d p(150, 2);
  for (int i = 0; i < p.rows(); ++i) p.row(i) << u(rng), u(rng);
  const SparseTriangles t = delaunay_2d(p);
  CHECK(t.rows() > 250);  // ≈ 2n − hull − 2
  for (int f = 0; f < t.rows(); ++f) {
    const Eigen::Vector2d a = p.row(t(f, 0)), b = p.row(t(f, 1)), c = p.row(t(f, 2));
    CHECK(((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x()) > 0);  // counter-clockwise
    Eigen::Matrix3d m;
    for (int i = 0; i < p.rows(); ++i) {
      if (i == t(f, 0) || i == t(f, 1) || i == t(f, 2)) continue;
      const Eigen::Vector2d d = p.row(i);
      m << a.x() - d.x(), a.y() - d.y(), (a - d).squaredNorm(), b.x() - d.x(), b.y() - d.y(),
          (b - d).squaredNorm(), c.x() - d.x(), c.y() - d.y(), (c - d).squaredNorm();
      REQUIRE(m.determinant() <= 1e-6 * (1 + std::abs(m.determinant())));
    }
  }
}

TEST_CASE("sparse triangulation leaves the mouth open and faces the front") {
  const Pipeline& p = pipeline();
  const auto& tri = p.tri;
  std::printf(
      "sparse triangulation: %d markers, %d triangles, %zu lip-gap edges, %d mouth / %d border removed\n",
      p.set.model.marker_count(), static_cast<int>(tri.triangles.rows()), tri.mouth_edges.size(),
      tri.removed_mouth, tri.removed_border);
  CHECK(tri.triangles.rows() > p.set.model.marker_count());
  CHECK(tri.removed_mouth > 0);
  // ICT faces look along +z.
  CHECK(tri.frontal_axis.z() > 0.7);
  std::vector<int> side(p.set.model.marker_count(), 0);
  for (int i : p.set.upper_lip) side[i] = 1;
  for (int i : p.set.lower_lip) side[i] = -1;
  int joined = 0;
  for (int f = 0; f < tri.triangles.rows(); ++f) {
    bool up = false, down = false;
    for (int k = 0; k < 3; ++k) up |= side[tri.triangles(f, k)] == 1, down |= side[tri.triangles(f, k)] == -1;
    joined += up && down;
  }
  CHECK(joined == 0);
  // Front-facing: normals agree with the frontal axis.
  const Eigen::MatrixX3d mean = p.set.model.shape(Eigen::VectorXd::Zero(p.set.model.mode_count()));
  const Eigen::MatrixX3d n = sparse_vertex_normals(mean, tri.triangles);
  int facing = 0, total = 0;
  for (int i = 0; i < n.rows(); ++i)
    if (n.row(i).norm() > 0) facing += n.row(i).dot(tri.frontal_axis.transpose()) > 0, ++total;
  CHECK(facing > 0.95 * total);
}
