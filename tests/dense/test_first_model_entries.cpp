// The second pass's entries from a first model (dense/first_model_entries.h), on planes whose answer is
// known: a grid reference whose middle is the lip band and whose second column the first model did not solve
// (outside the sparse coverage), a first model that puts the band 0.5 mm above it and leaves the column in
// place, and viseme scans that are planes, level or tilted, near or beyond the reach.
#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "common/error.h"
#include "dense/first_model_entries.h"

using namespace dh;

namespace {

constexpr int kSide = 21;  // grid vertices per side, 1 mm apart, centred on the origin

int vertex_at(int x, int y) { return y * kSide + x; }

// A kSide × kSide grid in the plane z = height(x, y), counter-clockwise from +z.
template <class Height>
void grid(const Height& height, RowMatrixX3f* positions, RowMatrixX3i* triangles) {
  positions->resize(kSide * kSide, 3);
  for (int y = 0; y < kSide; ++y)
    for (int x = 0; x < kSide; ++x) {
      const float px = static_cast<float>(x - kSide / 2), py = static_cast<float>(y - kSide / 2);
      positions->row(vertex_at(x, y)) << px, py, height(px, py);
    }
  triangles->resize(2 * (kSide - 1) * (kSide - 1), 3);
  int t = 0;
  for (int y = 0; y + 1 < kSide; ++y)
    for (int x = 0; x + 1 < kSide; ++x) {
      triangles->row(t++) << vertex_at(x, y), vertex_at(x + 1, y), vertex_at(x + 1, y + 1);
      triangles->row(t++) << vertex_at(x, y), vertex_at(x + 1, y + 1), vertex_at(x, y + 1);
    }
}

struct Setup {
  RowMatrixX3f reference;
  RowMatrixX3i triangles;
  std::vector<RowMatrixX3f> scans;  // per viseme, same triangles as the reference
  std::vector<TransferViseme> visemes;
  MatchedVisemes matched;
  DensifyResult first;
  Eigen::MatrixXd beta, prior;
};

// Visemes: 0 = the reference itself; 1 = the plane z = 1.5; 2 = z = 0.5 + 0.5 x (tilted); 3 = z = 6 (beyond
// the 4 mm reach from the first model's 0.5 mm). The band: |x|, |y| ≤ 4; everything else is skin, and its
// column x = −9, y = −9..9 (inside the scans: a line through their border may miss) is past the first model's solved
// region, with no entries from the transfer: there viseme 1 lies 1.5 mm from the first model (within the
// skin's 2 mm reach), visemes 2 and 3 4 and 6 mm.
// (Filled in place: the visemes point into the set-up.)
void make_planes(Setup* out) {
  Setup& s = *out;
  grid([](float, float) { return 0.0f; }, &s.reference, &s.triangles);
  const std::vector<std::function<float(float, float)>> heights = {
      [](float, float) { return 0.0f; }, [](float, float) { return 1.5f; },
      [](float x, float) { return 0.5f + 0.5f * x; }, [](float, float) { return 6.0f; }};
  const int d = static_cast<int>(heights.size()), V = kSide * kSide;
  s.scans.resize(d);
  RowMatrixX3i unused;
  for (int i = 0; i < d; ++i) grid(heights[i], &s.scans[i], &unused);
  for (int i = 0; i < d; ++i) s.visemes.push_back({Eigen::MatrixX3d(), &s.scans[i], &s.triangles, "plane"});
  s.matched.positions.assign(d, Eigen::MatrixX3d::Zero(V, 3));
  s.matched.present.assign(d, std::vector<std::uint8_t>(V, 0));
  s.matched.on_rim.assign(V, 0);
  s.matched.inner_lip.assign(V, 0);
  for (int y = 0; y < kSide; ++y)
    for (int x = 0; x < kSide; ++x)
      if (std::abs(x - kSide / 2) <= 4 && std::abs(y - kSide / 2) <= 4) s.matched.inner_lip[vertex_at(x, y)] = 1;
  s.matched.positions[0] = s.reference.cast<double>();
  s.matched.present[0].assign(V, 1);
  // The first model: q = 1, its one mode moving the band by +0.5 mm in z per unit β; every viseme at β = 1.
  s.first.mean = s.reference.cast<double>();
  s.first.modes = Eigen::MatrixXd::Zero(3 * V, 1);
  for (int v = 0; v < V; ++v)
    if (s.matched.inner_lip[v]) s.first.modes(3 * v + 2, 0) = 0.5;
  s.first.solved.assign(V, 1);
  for (int y = 1; y + 1 < kSide; ++y) {
    s.first.solved[vertex_at(1, y)] = 0;
    s.matched.present[0][vertex_at(1, y)] = 0;  // uncovered: the transfer gave not even the reference's own
    s.matched.positions[0].row(vertex_at(1, y)).setZero();
  }
  s.beta = Eigen::MatrixXd::Ones(d, 1);
  s.prior = Eigen::MatrixXd::Constant(3 * V, 1, 7.0);
}

}  // namespace

TEST_CASE("first model's entries: each band vertex takes the scan's point nearest the first model's, none beyond reach") {
  Setup s;
  make_planes(&s);
  const FirstModelEntries r = first_model_entries(s.first, s.beta, s.matched, s.visemes, 0, s.triangles, s.prior);
  const int V = kSide * kSide, band = 81;
  CHECK(r.band.vertices == band);
  CHECK(r.band.sought == 3L * band);
  CHECK(r.band.entries == 2L * band);  // visemes 1 and 2; viseme 3 lies 5.5 mm from the first model
  const Eigen::Vector3d tilted_normal = Eigen::Vector3d(-0.5, 0, 1).normalized();
  for (int v = 0; v < V; ++v) {
    const Eigen::Vector3d predicted = s.reference.row(v).cast<double>().transpose() + Eigen::Vector3d(0, 0, 0.5);
    if (!s.first.solved[v]) continue;  // the next case
    if (!s.matched.inner_lip[v]) {
      for (int i = 1; i < 4; ++i) CHECK_FALSE(r.matched.present[i][v]);  // the skin is left as the transfer had it
      CHECK(r.prior_modes(3 * v + 2, 0) == 7.0);
      continue;
    }
    CHECK(r.matched.present[0][v]);  // the reference keeps its own vertices
    CHECK(r.matched.positions[0].row(v) == s.reference.row(v).cast<double>());
    REQUIRE(r.matched.present[1][v]);
    CHECK((r.matched.positions[1].row(v).transpose() - Eigen::Vector3d(predicted.x(), predicted.y(), 1.5)).norm() < 1e-5);
    // Tilted: not the vertical line's crossing but the plane's point nearest the prediction (its tangent
    // plane), which lies off that crossing along the skin. Along x = 0 the prediction is on the plane itself.
    REQUIRE(r.matched.present[2][v]);
    const double offset = (predicted - Eigen::Vector3d(0, 0, 0.5)).dot(tilted_normal);
    const Eigen::Vector3d nearest = predicted - offset * tilted_normal;
    CHECK((r.matched.positions[2].row(v).transpose() - nearest).norm() < 1e-4);
    CHECK_FALSE(r.matched.present[3][v]);
    // The band's prior is the first model's modes.
    CHECK(r.prior_modes(3 * v + 2, 0) == 0.5);
  }
}

TEST_CASE("first model's entries: the skin past the solved region takes the scan's point within its reach, and the reference's own") {
  Setup s;
  make_planes(&s);
  const FirstModelEntries r = first_model_entries(s.first, s.beta, s.matched, s.visemes, 0, s.triangles, s.prior);
  const int column = kSide - 2;
  CHECK(r.past_solved.vertices == column);
  CHECK(r.past_solved.sought == 3L * column);
  CHECK(r.past_solved.entries == column);  // viseme 1 only: 2 and 3 lie 4 and 6 mm away
  for (int y = 1; y + 1 < kSide; ++y) {
    const int v = vertex_at(1, y);
    CAPTURE(y);
    REQUIRE(r.matched.present[0][v]);
    CHECK(r.matched.positions[0].row(v) == s.reference.row(v).cast<double>());
    REQUIRE(r.matched.present[1][v]);
    const Eigen::RowVector3d on_plane(s.reference(v, 0), s.reference(v, 1), 1.5);
    CHECK((r.matched.positions[1].row(v) - on_plane).norm() < 1e-5);
    CHECK_FALSE(r.matched.present[2][v]);
    CHECK_FALSE(r.matched.present[3][v]);
    CHECK(r.prior_modes.middleRows(3 * v, 3).isZero());  // the first model's modes there, not the given 7
  }
  // Off: the column is left as the transfer had it.
  const FirstModelEntries off =
      first_model_entries(s.first, s.beta, s.matched, s.visemes, 0, s.triangles, s.prior, {.past_solved = false});
  CHECK(off.past_solved.vertices == 0);
  CHECK(off.past_solved.sought == 0);
  CHECK(off.band.entries == r.band.entries);
  for (int y = 1; y + 1 < kSide; ++y) {
    for (int i = 0; i < 4; ++i) CHECK_FALSE(off.matched.present[i][vertex_at(1, y)]);
    CHECK(off.prior_modes(3 * vertex_at(1, y) + 2, 0) == 7.0);
  }
}

TEST_CASE("first model's entries: the same for any thread count, and inputs that disagree are refused") {
  Setup s;
  make_planes(&s);
  const FirstModelEntries one = first_model_entries(s.first, s.beta, s.matched, s.visemes, 0, s.triangles, s.prior, {}, 1);
  const FirstModelEntries all = first_model_entries(s.first, s.beta, s.matched, s.visemes, 0, s.triangles, s.prior, {}, 0);
  for (size_t i = 0; i < one.matched.positions.size(); ++i) {
    CHECK(one.matched.present[i] == all.matched.present[i]);
    CHECK(one.matched.positions[i] == all.matched.positions[i]);
  }
  s.beta = Eigen::MatrixXd::Ones(3, 1);
  CHECK_THROWS_WITH_AS(first_model_entries(s.first, s.beta, s.matched, s.visemes, 0, s.triangles, s.prior),
                       doctest::Contains("4 visemes, but 3 rows of coefficients"), Error);
}
