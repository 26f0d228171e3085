// unfold.h: the modes and the mean smoothed where they fold the skin, and nowhere else.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "common/error.h"
#include "common/mesh_adjacency.h"
#include "dense/folded_triangles.h"
#include "dense/unfold.h"

namespace {

// An n × n grid of 1 mm squares in the plane z = 0, two triangles a square (normals +z).
struct Grid {
  int n;
  Eigen::MatrixX3d mean;
  dh::RowMatrixX3i triangles;
  explicit Grid(int side) : n(side), mean(side * side, 3), triangles(2 * (side - 1) * (side - 1), 3) {
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) mean.row(y * n + x) << x, y, 0;
    int f = 0;
    for (int y = 0; y + 1 < n; ++y)
      for (int x = 0; x + 1 < n; ++x) {
        const int a = y * n + x;
        triangles.row(f++) << a, a + 1, a + n;
        triangles.row(f++) << a + 1, a + n + 1, a + n;
      }
  }
  int at(int x, int y) const { return y * n + x; }
};

// Mode 1 a smooth swell towards +x (at most 0.2 mm per unit of α, which folds nothing), mode 2 zero: the
// truth. Then mode 2 of one vertex is given noise of 1.5 mm per unit along y, which at α = (1, 1) carries
// it across its neighbours' edges.
Eigen::MatrixXd smooth_modes(const Grid& g) {
  Eigen::MatrixXd modes = Eigen::MatrixXd::Zero(3 * g.mean.rows(), 2);
  for (Eigen::Index v = 0; v < g.mean.rows(); ++v) modes(3 * v, 0) = 0.2 * std::sin(0.3 * g.mean(v, 1));
  return modes;
}

long folds(const Grid& g, const Eigen::MatrixXd& modes, const Eigen::MatrixXd& alpha) {
  long n = 0;
  for (Eigen::Index i = 0; i < alpha.rows(); ++i)
    for (std::uint8_t f : dh::folded_triangle_mask(g.mean, g.triangles, modes, alpha.row(i).transpose()))
      n += f;
  return n;
}

}  // namespace

TEST_CASE("unfold modes: a vertex whose noisy mode folds its triangles is drawn back, the rest stays") {
  const Grid g(15);
  const auto neighbours = dh::vertex_neighbours(g.triangles, g.mean.rows());
  const std::vector<std::uint8_t> solved(g.mean.rows(), 1);
  const Eigen::MatrixXd truth = smooth_modes(g);
  Eigen::MatrixXd modes = truth;
  const int noisy = g.at(7, 7);
  modes(3 * noisy + 1, 1) = 1.5;
  Eigen::MatrixXd alpha(3, 2);
  alpha << 1, 1, -1, 0.5, 0.5, -1;
  const long before = folds(g, modes, alpha);
  REQUIRE(before > 0);
  const Eigen::MatrixXd noisy_modes = modes;

  const dh::UnfoldResult r = dh::unfold_modes(g.mean, g.triangles, neighbours, solved, alpha, {}, &modes);
  CHECK(r.folded_before == before);
  CHECK(r.folded_after == folds(g, modes, alpha));
  CHECK(r.folded_after == 0);
  CHECK(r.stop_reason == "no fold left");
  CHECK(r.rounds >= 1);
  // One step of 0.5 towards its neighbours (whose mode 2 is zero) halves the noisy vertex's error, 1.5 → 0.75
  // mm, and that unfolds it: the rounds stop there.
  const double error = (modes.middleRows<3>(3 * noisy) - truth.middleRows<3>(3 * noisy)).norm();
  CHECK(r.rounds == 1);
  CHECK(error == doctest::Approx(0.75).epsilon(0.01));
  // Vertices farther than rings + rounds from it were never marked or averaged: bit for bit as they were.
  const dh::UnfoldOptions o;
  for (int y = 0; y < g.n; ++y)
    for (int x = 0; x < g.n; ++x)
      if (std::max(std::abs(x - 7), std::abs(y - 7)) > o.rings + 1 + o.rounds)
        CHECK(modes.middleRows<3>(3 * g.at(x, y)) == noisy_modes.middleRows<3>(3 * g.at(x, y)));
}

TEST_CASE("unfold modes: modes that fold nothing are left exactly as they are") {
  const Grid g(9);
  const auto neighbours = dh::vertex_neighbours(g.triangles, g.mean.rows());
  const std::vector<std::uint8_t> solved(g.mean.rows(), 1);
  Eigen::MatrixXd modes = smooth_modes(g);
  const Eigen::MatrixXd original = modes;
  Eigen::MatrixXd alpha(2, 2);
  alpha << 3, 0, -3, 0;
  const dh::UnfoldResult r = dh::unfold_modes(g.mean, g.triangles, neighbours, solved, alpha, {}, &modes);
  CHECK(r.folded_before == 0);
  CHECK(r.rounds == 0);
  CHECK(r.smoothed == 0);
  CHECK(modes == original);
}

TEST_CASE("unfold modes: an unsolved vertex is neither moved nor averaged in") {
  const Grid g(9);
  const auto neighbours = dh::vertex_neighbours(g.triangles, g.mean.rows());
  std::vector<std::uint8_t> solved(g.mean.rows(), 1);
  Eigen::MatrixXd modes = smooth_modes(g);
  const int noisy = g.at(4, 4), unsolved = g.at(5, 4);
  modes(3 * noisy + 1, 1) = 1.5;
  solved[unsolved] = 0;
  modes(3 * unsolved + 2, 1) = 1000;  // what an unsolved vertex holds must not reach its neighbours
  Eigen::MatrixXd alpha(1, 2);
  alpha << 1, 1;
  const dh::UnfoldResult r = dh::unfold_modes(g.mean, g.triangles, neighbours, solved, alpha, {}, &modes);
  CHECK(r.smoothed > 0);
  CHECK(modes(3 * unsolved + 2, 1) == 1000);
  for (int v : neighbours[unsolved])
    if (v != unsolved) CHECK(std::abs(modes(3 * v + 2, 1)) < 1e-12);
  // The noisy vertex's triangles fold no more; those at the unsolved vertex are not tested.
  CHECK(r.folded_after == 0);
}

TEST_CASE("unfold modes: mismatched sizes and a step outside 0 to 1 are refused") {
  const Grid g(4);
  const auto neighbours = dh::vertex_neighbours(g.triangles, g.mean.rows());
  const std::vector<std::uint8_t> solved(g.mean.rows(), 1);
  Eigen::MatrixXd modes = Eigen::MatrixXd::Zero(3 * g.mean.rows(), 2);
  const Eigen::MatrixXd alpha = Eigen::MatrixXd::Ones(2, 2);
  dh::UnfoldOptions o;
  o.step = 0;
  CHECK_THROWS_WITH_AS(dh::unfold_modes(g.mean, g.triangles, neighbours, solved, alpha, o, &modes),
                       doctest::Contains("step must be in (0, 1]"), dh::Error);
  Eigen::MatrixXd short_modes = Eigen::MatrixXd::Zero(3 * g.mean.rows() - 3, 2);
  CHECK_THROWS_WITH_AS(dh::unfold_modes(g.mean, g.triangles, neighbours, solved, alpha, {}, &short_modes),
                       doctest::Contains("mode rows"), dh::Error);
}

TEST_CASE("unfold mean: a vertex tangled across its neighbour is drawn back, the border and the rest stay") {
  const Grid g(12);
  const auto neighbours = dh::vertex_neighbours(g.triangles, g.mean.rows());
  Eigen::MatrixX3d mean = g.mean;
  const int tangled = g.at(5, 5);
  mean(tangled, 0) += 1.6;  // past its neighbour (6, 5): the triangles around it show their backs
  const Eigen::MatrixX3d before = mean;
  const dh::UnfoldResult r = dh::unfold_mean(g.triangles, neighbours, {}, &mean);
  CHECK(r.folded_before > 0);
  CHECK(r.folded_after == 0);
  CHECK(r.stop_reason == "no fold left");
  // Back towards its place, and the plane stays a plane.
  CHECK((mean.row(tangled) - g.mean.row(tangled)).norm() < 1.0);
  CHECK(mean.col(2).cwiseAbs().maxCoeff() == 0);
  for (int y = 0; y < g.n; ++y)
    for (int x = 0; x < g.n; ++x) {
      const int v = g.at(x, y);
      const bool border = x == 0 || y == 0 || x == g.n - 1 || y == g.n - 1;
      const bool far = std::max(std::abs(x - 5), std::abs(y - 5)) > 2 + r.rounds;
      if (border || far) CHECK(mean.row(v) == before.row(v));
    }
}

TEST_CASE("unfold mean: a mesh with no crease is left exactly as it is") {
  const Grid g(6);
  const auto neighbours = dh::vertex_neighbours(g.triangles, g.mean.rows());
  Eigen::MatrixX3d mean = g.mean;
  for (Eigen::Index v = 0; v < mean.rows(); ++v)
    mean(v, 2) = 0.3 * std::sin(mean(v, 0));  // curved, not creased
  const Eigen::MatrixX3d before = mean;
  const dh::UnfoldResult r = dh::unfold_mean(g.triangles, neighbours, {}, &mean);
  CHECK(r.folded_before == 0);
  CHECK(r.smoothed == 0);
  CHECK(mean == before);
}
