// ctest: one-process, group=synthetic-face
// The affine normal transfer (dense/normal_transfer.h, paper §4.2, Fig. 3) on the synthetic face (fixture:
// synthetic_pipeline.h): matched points on the true surface location, the same whatever the thread count,
// a refused scan named on its worker thread; and the facet coordinates of one point.
#include <doctest/doctest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "common/error.h"
#include "dense/normal_transfer.h"
#include "synthetic_pipeline.h"

using namespace dh;
using namespace dh::test;

TEST_CASE("normal transfer: hit rate and matched points on the true surface location") {
  const Pipeline& p = pipeline();
  const auto& m = p.matched;
  const auto& ref = p.set.scans[0];
  const int V = static_cast<int>(m.coordinates.size());
  std::printf("transfer (synthetic): %d of %d reference vertices covered\n", m.covered, V);
  CHECK(m.covered > V / 3);
  for (size_t j = 1; j < m.positions.size(); ++j) {
    const RowMatrixX3f truth_mesh = test::ict_face().deformed(p.set.scans[j].weights);
    std::vector<double> err;
    for (int v = 0; v < V; ++v) {
      if (!m.present[j][v] || ref.source_triangle[v] < 0) continue;
      const Eigen::Vector3d truth =
          test::true_location(truth_mesh, ref.source_triangle[v], ref.source_bary[v]);
      err.push_back((m.positions[j].row(v).transpose() - truth).norm());
    }
    const double med = median(err);
    std::printf("  viseme %zu: hit rate %.2f %%, median error to the true location %.3f mm\n", j,
                100 * m.hit_rate[j], med);
    // Misses are mostly lip vertices whose line crosses the mouth opening in the other viseme. (The lines
    // from the markers' gradients miss a few more than the affine transfer's, 95.9 against 96.0 % at worst,
    // and their points lie nearer: median 0.130 against 0.140 mm in viseme 5.)
    CHECK(m.hit_rate[j] >= 0.955);
    CHECK(med < 0.5);
  }
}

TEST_CASE("normal transfer: the same matched points whatever the thread count") {
  const Pipeline& p = pipeline();
  const MatchedVisemes one = transfer_visemes(transfer_input(p), 0, p.set.model.triangles, {}, 1);
  const MatchedVisemes three = transfer_visemes(transfer_input(p), 0, p.set.model.triangles, {}, 3);
  REQUIRE(one.positions.size() == p.matched.positions.size());
  for (size_t j = 0; j < one.positions.size(); ++j) {
    CHECK(one.present[j] == p.matched.present[j]);
    CHECK(three.present[j] == p.matched.present[j]);
    // Bit for bit (the fixture ran with the default 2 threads).
    CHECK((one.positions[j].array() == p.matched.positions[j].array()).all());
    CHECK((three.positions[j].array() == p.matched.positions[j].array()).all());
  }
  CHECK(one.covered == p.matched.covered);
}

TEST_CASE("normal transfer: a scan the ray caster refuses fails on its worker thread with a clear error") {
  // Viseme 1's scan as a point cloud (its vertices, no triangles): the ray caster of that viseme throws.
  // With 2 threads the old fixed split ran viseme 1 on the second thread, where nothing caught it
  // (std::terminate); the pool rethrows it here, naming the scan.
  const Pipeline& p = pipeline();
  std::vector<TransferViseme> vis = transfer_input(p);
  const RowMatrixX3i no_triangles(0, 3);
  vis[1].triangles = &no_triangles;
  for (const int threads : {2, 1, 4})
    CHECK_THROWS_WITH_AS(transfer_visemes(vis, 0, p.set.model.triangles, {}, threads),
                         "scan_1: cannot transfer onto this scan: ray casting: the mesh has no triangles",
                         Error);
  // A triangle that refers past the last vertex is refused too (Embree would read out of bounds).
  RowMatrixX3i bad = p.set.scans[2].mesh.triangles;
  bad(5, 1) = static_cast<int>(p.registered[2].rows());
  vis = transfer_input(p);
  vis[2].triangles = &bad;
  const std::string V = std::to_string(p.registered[2].rows());
  const std::string expected =
      "scan_2: cannot transfer onto this scan: ray casting: triangle 5 refers to vertex " + V +
      " but the mesh has " + V + " vertices";
  CHECK_THROWS_WITH_AS(transfer_visemes(vis, 0, p.set.model.triangles, {}, 2), expected.c_str(), Error);
}

TEST_CASE("facet coordinates solve M = H + tN on a curved facet") {
  Eigen::Matrix3d P, N;
  P << 0, 10, 0, 0, 0, 10, 0, 0, 0;
  N.col(0) = Eigen::Vector3d(-0.3, -0.2, 1).normalized();
  N.col(1) = Eigen::Vector3d(0.4, -0.1, 1).normalized();
  N.col(2) = Eigen::Vector3d(0.1, 0.5, 1).normalized();
  const double a0 = 0.2, b0 = 0.5, t0 = 3.0;
  const Eigen::Vector3d w(a0, b0, 1 - a0 - b0);
  const Eigen::Vector3d M = P * w + t0 * (N * w);
  double a, b, t;
  REQUIRE(solve_facet_coordinates(M, P, N, 30, &a, &b, &t));
  CHECK(a == doctest::Approx(a0).epsilon(1e-7));
  CHECK(b == doctest::Approx(b0).epsilon(1e-7));
  CHECK(t == doctest::Approx(t0).epsilon(1e-7));
}
