// The truth comparison (dense/truth_comparison.h) on a planar grid whose errors are known: a model offset by
// a fixed vector from a truth that its modes span, so every error, its split along the normal and across it,
// the moving region, the floors and the held-out form have values computed by hand.
#include <doctest/doctest.h>

#include <Eigen/QR>
#include <cmath>

#include "common/error.h"
#include "common/grid_mesh.h"
#include "dense/truth_comparison.h"

using namespace dh;

namespace {

constexpr int kW = 10, kH = 6;  // 11 × 7 vertices, 1 mm apart, in z = 0
constexpr int kVisemes = 5, kModes = 2;

// The visemes' α (d × q), and each vertex's displacement per unit α: in the plane (so the true normal stays
// ±z), 3 mm along x per unit α₁ growing linearly from 0 at x = 0 to 3 at x = W, and 1 mm along y per unit α₂
// everywhere.
struct Plane {
  RowMatrixX3f grid;
  RowMatrixX3i triangles;
  Eigen::MatrixXd alpha{kVisemes, kModes};
  Eigen::MatrixXd modes;  // 3V × q
  std::vector<Eigen::MatrixX3d> places;
};

Plane plane() {
  Plane p;
  test::grid_mesh(kW, kH, 1.0f, &p.grid, &p.triangles);
  p.alpha << 0.0, 0.0,  //
      1.0, 0.2,         //
      -0.5, 0.4,        //
      0.3, -0.6,        //
      0.8, 0.5;
  const Eigen::Index V = p.grid.rows();
  p.modes = Eigen::MatrixXd::Zero(3 * V, kModes);
  for (Eigen::Index v = 0; v < V; ++v) {
    p.modes(3 * v, 0) = 3.0 * p.grid(v, 0) / kW;
    p.modes(3 * v + 1, 1) = 1.0;
  }
  for (int i = 0; i < kVisemes; ++i) {
    const Eigen::VectorXd d = p.modes * p.alpha.row(i).transpose();
    Eigen::MatrixX3d x = p.grid.cast<double>();
    for (Eigen::Index v = 0; v < V; ++v) x.row(v) += d.segment<3>(3 * v).transpose();
    p.places.push_back(x);
  }
  return p;
}

// The model: the truth's modes, its mean offset by `offset` at every vertex.
DensifyResult offset_model(const Plane& p, const Eigen::RowVector3d& offset) {
  DensifyResult m;
  m.mean = p.grid.cast<double>().rowwise() + offset;
  m.modes = p.modes;
  return m;
}

std::vector<VisemeTruth> truth_of(const Plane& p, const std::vector<Eigen::MatrixX3d>& scan_points) {
  std::vector<VisemeTruth> t;
  const char* labels[kVisemes] = {"v0", "v1", "v2", "v3", "v4"};
  for (int i = 0; i < kVisemes; ++i) t.push_back({labels[i], p.places[i], scan_points[i]});
  return t;
}

}  // namespace

TEST_CASE("truth comparison: a model offset from a truth it spans gives the offset, split along the normal and across it") {
  const Plane p = plane();
  const DensifyResult model = offset_model(p, Eigen::RowVector3d(0.4, 0.0, 0.3));
  const CorrespondenceReport r = compare_with_truth(model, p.alpha, truth_of(p, p.places), p.triangles);
  CHECK(r.vertices == (kW + 1) * (kH + 1));
  // α₁ spans 1.5 over the visemes and α₂ 1.1: a vertex moves more than 2 mm between some two of them where
  // 3x/W mm along x and 1 mm along y per unit add up to that (counted here pair by pair).
  int expected_moving = 0;
  for (Eigen::Index v = 0; v < p.grid.rows(); ++v) {
    double span = 0;
    for (int i = 0; i < kVisemes; ++i)
      for (int j = i + 1; j < kVisemes; ++j) span = std::max(span, (p.places[i].row(v) - p.places[j].row(v)).norm());
    expected_moving += span > 2.0;
  }
  CHECK(expected_moving > 10);
  CHECK(expected_moving < r.vertices);
  CHECK(r.moving_vertices == expected_moving);
  for (const ErrorSummary& e : {r.all, r.moving}) {
    CHECK(e.rms_mm == doctest::Approx(0.5));
    CHECK(e.p95_mm == doctest::Approx(0.5));
    CHECK(e.normal_mm == doctest::Approx(0.3));
    CHECK(e.sliding_mm == doctest::Approx(0.4));
  }
  CHECK(r.moving.entries == static_cast<long>(kVisemes) * expected_moving);
  CHECK(r.visemes.size() == kVisemes);
  // The truth lies in the span of [1 β]: both floors vanish (the scans here are the truth).
  CHECK(r.floor_mm < 1e-9);
  CHECK(r.transfer_floor_mm < 1e-9);
  CHECK(r.held_out_moving.entries == 0);
}

TEST_CASE("truth comparison: the shading, the triangles' normals against the truth's") {
  const Plane p = plane();
  // Offset: every triangle parallel to the truth's, no angle.
  const CorrespondenceReport offset = compare_with_truth(offset_model(p, Eigen::RowVector3d(0.4, 0.0, 0.3)),
                                                         p.alpha, truth_of(p, p.places), p.triangles);
  CHECK(offset.normal_angle_deg < 1e-6);
  CHECK(offset.transfer_floor_normal_angle_deg < 1e-6);
  // The mean tilted to z = 0.1 x: at viseme i the modes stretch x by 1 + 3 α₁ / W, so every triangle's slope
  // there is 0.1 / (1 + 3 α₁ / W), its normal that far from the truth's +z.
  DensifyResult tilted = offset_model(p, Eigen::RowVector3d::Zero());
  tilted.mean.col(2) = 0.1 * tilted.mean.col(0);
  const CorrespondenceReport r = compare_with_truth(tilted, p.alpha, truth_of(p, p.places), p.triangles);
  double sum = 0;
  for (int i = 0; i < kVisemes; ++i) {
    const double expected = std::atan(0.1 / (1 + 3 * p.alpha(i, 0) / kW)) * 180 / M_PI;
    CHECK(r.visemes[i].normal_angle_deg == doctest::Approx(expected).epsilon(1e-9));
    CHECK(r.visemes[i].transfer_floor_normal_angle_deg < 1e-6);  // the floor is the truth here
    sum += expected * expected;
  }
  // Every viseme counts the same moving triangles.
  CHECK(r.normal_angle_deg == doctest::Approx(std::sqrt(sum / kVisemes)).epsilon(1e-9));
}

TEST_CASE("truth comparison: the perfect-transfer floor is eq. 3's least squares of the scans' points") {
  const Plane p = plane();
  // The scans' points: the true places plus a noise known per viseme and vertex (along z, ±0.2 mm).
  std::vector<Eigen::MatrixX3d> noisy = p.places;
  for (int i = 0; i < kVisemes; ++i)
    for (Eigen::Index v = 0; v < noisy[i].rows(); ++v) noisy[i](v, 2) += 0.2 * std::sin(1.7 * static_cast<double>(v) + 2.3 * i);
  // Each vertex fitted by a QR of G = [1 β] over the visemes, independently of least_squares_floor's normal
  // equations.
  Eigen::MatrixXd G(kVisemes, kModes + 1);
  G.col(0).setOnes();
  G.rightCols(kModes) = p.alpha;
  for (int at = 0; at < kVisemes; ++at) {
    const Eigen::MatrixX3d floor = least_squares_floor(p.alpha, noisy, at);
    for (Eigen::Index v : {0, 17, 40, 76}) {
      Eigen::MatrixXd x(kVisemes, 3);
      for (int i = 0; i < kVisemes; ++i) x.row(i) = noisy[i].row(v);
      const Eigen::MatrixXd c = G.colPivHouseholderQr().solve(x);
      CHECK((floor.row(v) - G.row(at) * c).norm() < 1e-9);
    }
  }
  const DensifyResult model = offset_model(p, Eigen::RowVector3d::Zero());
  const CorrespondenceReport r = compare_with_truth(model, p.alpha, truth_of(p, noisy), p.triangles);
  CHECK(r.moving.rms_mm < 1e-9);  // the model is the truth
  CHECK(r.floor_mm < 1e-9);
  // The least squares keep part of the noise (5 visemes, 3 coefficients): between none and all of it.
  double noise = 0;
  for (int i = 0; i < kVisemes; ++i) noise += (noisy[i] - p.places[i]).squaredNorm();
  noise = std::sqrt(noise / (kVisemes * p.grid.rows()));
  CHECK(r.transfer_floor_mm > 0.2 * noise);
  CHECK(r.transfer_floor_mm < noise);
}

TEST_CASE("truth comparison: the held-out form counts the moving vertices each held-out model solved") {
  const Plane p = plane();
  const DensifyResult model = offset_model(p, Eigen::RowVector3d::Zero());
  std::vector<HeldOutShape> held(kVisemes);
  for (int i = 0; i < kVisemes; ++i) {
    held[i].shape = p.places[i];
    held[i].shape.col(0).array() += 1.0;  // 1 mm off where solved
    held[i].solved.assign(static_cast<size_t>(p.grid.rows()), 1);
    for (Eigen::Index v = 0; v < p.grid.rows(); v += 3) {  // a third unsolved, far off: not counted
      held[i].solved[static_cast<size_t>(v)] = 0;
      held[i].shape(v, 2) += 50.0;
    }
  }
  const CorrespondenceReport r = compare_with_truth(model, p.alpha, truth_of(p, p.places), p.triangles, held);
  CHECK(r.held_out_moving.rms_mm == doctest::Approx(1.0));
  CHECK(r.held_out_moving.sliding_mm == doctest::Approx(1.0));
  CHECK(r.held_out_moving.entries > 0);
  CHECK(r.held_out_moving.entries < r.moving.entries);
  for (const VisemeCorrespondence& v : r.visemes) CHECK(v.held_out_moving.rms_mm == doctest::Approx(1.0));
}

TEST_CASE("truth comparison: counts that disagree are refused") {
  const Plane p = plane();
  const DensifyResult model = offset_model(p, Eigen::RowVector3d::Zero());
  std::vector<VisemeTruth> t = truth_of(p, p.places);
  CHECK_THROWS_AS(compare_with_truth(model, p.alpha.topRows(4), t, p.triangles), Error);
  t[2].scan_points = t[2].scan_points.topRows(10).eval();  // eval: a copy, not a view of what it replaces
  CHECK_THROWS_WITH_AS(compare_with_truth(model, p.alpha, t, p.triangles), doctest::Contains("viseme v2"), Error);
  std::vector<HeldOutShape> held(2);
  CHECK_THROWS_AS(compare_with_truth(model, p.alpha, truth_of(p, p.places), p.triangles, held), Error);
}

TEST_CASE("points on a scan: a place on the scan takes the scan.s noisy point there, and one off it stands for itself") {
  RowMatrixX3f clean;
  RowMatrixX3i triangles;
  test::grid_mesh(4, 4, 2.0f, &clean, &triangles);
  RowMatrixX3f noisy = clean;
  for (Eigen::Index v = 0; v < noisy.rows(); ++v) noisy(v, 2) = 0.1f * static_cast<float>(v % 3);
  Eigen::MatrixX3d places(3, 3);
  places << 1.0, 1.0, 0.0,  // inside the first square's triangle (0, 1, 6): (1, 1) is on its diagonal
      4.0, 4.0, 0.0,        // on vertex 12
      3.0, 3.0, 2.0;        // 2 mm above the scan: no skin there
  long missing = 0;
  const Eigen::MatrixX3d on = points_on_scan(places, clean, triangles, noisy, 0.5, &missing);
  CHECK(missing == 1);
  // (1, 1) is halfway along the diagonal from vertex 0 to vertex 6: their noise blended half and half.
  CHECK(on(0, 2) == doctest::Approx(0.5 * (noisy(0, 2) + noisy(6, 2))));
  CHECK((on.row(0).head<2>() - Eigen::RowVector2d(1, 1)).norm() < 1e-6);
  CHECK(on(1, 2) == doctest::Approx(noisy(12, 2)));
  CHECK((on.row(2) - places.row(2)).norm() == 0.0);
  CHECK_THROWS_AS(points_on_scan(places, clean, triangles, noisy.topRows(5)), Error);
}
