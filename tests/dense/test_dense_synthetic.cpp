// ctest: one-process
// Paper §4 on a synthetic face with known truth (tests/dense/synthetic_face.h): closest points, the
// sparse triangulation's open mouth, ICP from arbitrary poses, the affine normal transfer and the
// densification, each bounded against the truth. The cases share one synthetic set and its fits (a static
// fixture), so they run in one process: under the sanitizer build each case used to rebuild it.
#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>

#include "common/error.h"
#include "dense/closest_point.h"
#include "dense/densify.h"
#include "dense/normal_transfer.h"
#include "dense/sparse_scan_fit.h"
#include "dense/sparse_triangulation.h"
#include "dense/synthetic_face.h"

using namespace dh;
using dh::test::SyntheticSet;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

struct Pipeline {
  SyntheticSet set;
  SparseTriangulationResult tri;
  std::vector<ScanFitResult> fits;
  std::vector<RowMatrixX3f> registered;  // scans in the head frame
  MatchedVisemes matched;
  DensifyResult dense;
  Eigen::MatrixXd alpha;
};

const Pipeline& pipeline() {
  static const Pipeline p = [] {
    Pipeline r;
    r.set = test::make_synthetic_set({});
    r.set.model.triangles = (r.tri = triangulate_sparse_model(r.set.model)).triangles;
    const int d = static_cast<int>(r.set.scans.size());
    r.alpha.resize(d, r.set.model.mode_count());
    for (int i = 0; i < d; ++i) {
      const Mesh& m = r.set.scans[i].mesh;
      const MeshSurface surface(m.positions, m.triangles);
      const auto t0 = std::chrono::steady_clock::now();
      // These visemes are drawn from the model's own distribution (|α_k| ≲ 2σ_k), unlike scanned visemes
      // (up to ~12σ_k out on the sample): the Bayesian prior weight (noise variance, mm²) applies.
      ScanFitOptions fo;
      fo.prior_weight = 0.25;
      r.fits.push_back(fit_sparse_model_to_scan(r.set.model, surface, fo));
      std::printf("fit %d: %.3f s, %d iterations\n", i, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), r.fits.back().iterations);
      RowMatrixX3f reg(m.vertex_count(), 3);
      for (int v = 0; v < m.vertex_count(); ++v)
        reg.row(v) = r.fits.back().to_head(m.positions.row(v).cast<double>().transpose()).cast<float>().transpose();
      r.registered.push_back(reg);
      r.alpha.row(i) = r.fits.back().alpha.transpose();
    }
    std::vector<TransferViseme> vis(d);
    for (int i = 0; i < d; ++i) {
      vis[i].sparse = r.set.model.shape(r.fits[i].alpha);
      vis[i].positions = &r.registered[i];
      vis[i].triangles = &r.set.scans[i].mesh.triangles;
    }
    auto t1 = std::chrono::steady_clock::now();
    r.matched = transfer_visemes(vis, 0, r.set.model.triangles);
    std::printf("transfer %.3f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
    t1 = std::chrono::steady_clock::now();
    r.dense = densify(r.matched, r.alpha, r.registered[0], r.set.scans[0].mesh.triangles);
    std::printf("densify %.3f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
    return r;
  }();
  return p;
}

}  // namespace

TEST_CASE("closest point BVH agrees with brute force") {
  const auto& face = test::ict_face();
  const TriangleBvh bvh(face.neutral, face.triangles);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3f p = face.neutral.row(trial * 37 % face.neutral.rows()).transpose() +
                              Eigen::Vector3f(u(rng), u(rng), u(rng)) * 20.0f;
    const ClosestPointHit hit = bvh.closest(p);
    float best = std::numeric_limits<float>::infinity();
    for (int f = 0; f < face.triangles.rows(); ++f) {
      Eigen::Vector3f b;
      const Eigen::Vector3f q = closest_point_on_triangle(p, face.neutral.row(face.triangles(f, 0)),
                                                          face.neutral.row(face.triangles(f, 1)),
                                                          face.neutral.row(face.triangles(f, 2)), &b);
      best = std::min(best, (q - p).squaredNorm());
    }
    REQUIRE(hit.triangle >= 0);
    CHECK(std::sqrt(hit.distance_squared) == doctest::Approx(std::sqrt(best)).epsilon(1e-5));
  }
}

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
      m << a.x() - d.x(), a.y() - d.y(), (a - d).squaredNorm(), b.x() - d.x(), b.y() - d.y(), (b - d).squaredNorm(),
          c.x() - d.x(), c.y() - d.y(), (c - d).squaredNorm();
      REQUIRE(m.determinant() <= 1e-6 * (1 + std::abs(m.determinant())));
    }
  }
}

TEST_CASE("sparse triangulation leaves the mouth open and faces the front") {
  const Pipeline& p = pipeline();
  const auto& tri = p.tri;
  std::printf("sparse triangulation: %d markers, %d triangles, %zu lip-gap edges, %d mouth / %d border removed\n",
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

TEST_CASE("ICP recovers each scan's rigid transform from an arbitrary pose") {
  const Pipeline& p = pipeline();
  double worst_rot = 0, worst_t = 0;
  for (size_t i = 0; i < p.fits.size(); ++i) {
    const auto& f = p.fits[i];
    const auto& s = p.set.scans[i];
    const double rot = test::rotation_error_degrees(f.rotation, s.rotation);
    const double tr = (f.translation - s.translation).norm();
    worst_rot = std::max(worst_rot, rot), worst_t = std::max(worst_t, tr);
    CHECK_MESSAGE(f.ok, "scan " << i << " rms " << f.rms << " inliers " << f.inlier_fraction);
    CHECK(rot < 0.5);
    CHECK(tr < 1.0);
  }
  std::printf("ICP (synthetic, %zu scans): worst rotation error %.4f deg, worst translation error %.4f mm\n",
              p.fits.size(), worst_rot, worst_t);
}

TEST_CASE("ICP with a uniform scale finds scans in centimetres") {
  test::SyntheticOptions o;
  o.scans = 2;
  o.scale = 0.1;
  o.seed = 9;
  const SyntheticSet set = test::make_synthetic_set(o);
  ScanFitOptions fo;
  fo.estimate_scale = true;
  for (const auto& s : set.scans) {
    const MeshSurface surface(s.mesh.positions, s.mesh.triangles);
    const ScanFitResult f = fit_sparse_model_to_scan(set.model, surface, fo);
    CHECK(f.ok);
    CHECK(f.scale == doctest::Approx(0.1).epsilon(0.003));
    CHECK(test::rotation_error_degrees(f.rotation, s.rotation) < 0.5);
    CHECK((f.translation - s.translation).norm() / 0.1 < 1.0);
  }
}

TEST_CASE("a scan that does not overlap the face fails its fit") {
  // A flat plate 300 mm wide: markers find no face-shaped surface.
  const SyntheticSet& set = pipeline().set;
  Mesh plate;
  const int n = 60;
  plate.positions.resize(n * n, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) plate.positions.row(i * n + j) << i * 5.0f, j * 5.0f, 0.0f;
  plate.triangles.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      plate.triangles.row(f++) << i * n + j, (i + 1) * n + j, i * n + j + 1;
      plate.triangles.row(f++) << (i + 1) * n + j, (i + 1) * n + j + 1, i * n + j + 1;
    }
  const ScanFitResult r = fit_sparse_model_to_scan(set.model, MeshSurface(plate.positions, plate.triangles), {});
  CHECK_FALSE(r.ok);
}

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
      const Eigen::Vector3d truth = test::true_location(truth_mesh, ref.source_triangle[v], ref.source_bary[v]);
      err.push_back((m.positions[j].row(v).transpose() - truth).norm());
    }
    const double med = median(err);
    std::printf("  viseme %zu: hit rate %.2f %%, median error to the true location %.3f mm\n", j,
                100 * m.hit_rate[j], med);
    // Misses are mostly lip vertices whose line crosses the mouth opening in the other viseme.
    CHECK(m.hit_rate[j] >= 0.96);
    CHECK(med < 0.5);
  }
}

namespace {

// The fixture's transfer input again (reference 0), each viseme named "scan_<j>".
std::vector<TransferViseme> transfer_input(const Pipeline& p) {
  std::vector<TransferViseme> vis(p.registered.size());
  for (size_t i = 0; i < vis.size(); ++i) {
    vis[i].sparse = p.set.model.shape(p.fits[i].alpha);
    vis[i].positions = &p.registered[i];
    vis[i].triangles = &p.set.scans[i].mesh.triangles;
    vis[i].name = "scan_" + std::to_string(i);
  }
  return vis;
}

}  // namespace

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

TEST_CASE("densify recovers the dense modes: new faces from their sparse coefficients") {
  const Pipeline& p = pipeline();
  const auto& ref = p.set.scans[0];
  const auto& dense = p.dense;
  const SparseModel& model = p.set.model;
  const auto& face = test::ict_face();
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> rms, med_err;
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd z(model.mode_count());
    for (int k = 0; k < z.size(); ++k) z[k] = u(rng);
    const Eigen::VectorXf w = p.set.mixing * z.cast<float>();
    const RowMatrixX3f truth_mesh = face.deformed(w);
    Eigen::VectorXd x(3 * model.marker_count());
    for (int i = 0; i < model.marker_count(); ++i)
      x.segment<3>(3 * i) = truth_mesh.row(p.set.marker_vertices[i]).cast<double>().transpose();
    const Eigen::VectorXd alpha = model.modes.transpose() * (x - model.mean);
    const Eigen::MatrixX3d pred = dense_shape(dense, alpha);
    double sum = 0;
    std::vector<double> err;
    for (int v = 0; v < pred.rows(); ++v) {
      if (!dense.solved[v] || ref.source_triangle[v] < 0) continue;
      err.push_back(
          (pred.row(v).transpose() - test::true_location(truth_mesh, ref.source_triangle[v], ref.source_bary[v])).norm());
      sum += err.back() * err.back();
    }
    rms.push_back(std::sqrt(sum / static_cast<double>(err.size())));
    med_err.push_back(median(err));
  }
  const double med = median(rms), med_med = median(med_err);
  std::printf("densify (synthetic): %d solved vertices; new faces: median vertex error %.3f mm, RMS %.3f mm\n",
              dense.solved_count, med_med, med);
  CHECK(dense.solved_count > p.matched.covered * 9 / 10);
  // The RMS is dominated by inner-lip vertices the transfer cannot follow (paper §5 notes the same).
  CHECK(med_med < 0.3);
  CHECK(med < 1.5);
}
