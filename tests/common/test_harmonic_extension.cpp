// The (screened) harmonic extension over a mesh's edge graph (common/harmonic_extension.h), on planar grids
// whose answers are known: a linear function is harmonic, and a strip held at 1 at one end decays as
// e^(−s/ℓ) along it.
#include <doctest/doctest.h>

#include <cmath>

#include "common/error.h"
#include "common/grid_mesh.h"
#include "common/harmonic_extension.h"

using namespace dh;
using dh::test::grid_mesh;

TEST_CASE("harmonic extension: the plain fill of a grid's interior from its border reproduces a linear function") {
  RowMatrixX3f positions;
  RowMatrixX3i triangles;
  const int W = 12, H = 8;
  grid_mesh(W, H, 1.5f, &positions, &triangles);
  const Eigen::Index V = positions.rows();
  std::vector<std::uint8_t> known(V, 0);
  Eigen::MatrixXd values = Eigen::MatrixXd::Constant(V, 2, 1e3);  // the unknown rows' start must not matter
  Eigen::MatrixXd truth(V, 2);
  for (Eigen::Index v = 0; v < V; ++v) {
    const int x = static_cast<int>(v % (W + 1)), y = static_cast<int>(v / (W + 1));
    truth.row(v) << 2.0 * positions(v, 0) - 0.5 * positions(v, 1) + 3.0, -positions(v, 1);
    known[v] = x == 0 || y == 0 || x == W || y == H;
    if (known[v]) values.row(v) = truth.row(v);
  }
  for (const RowMatrixX3f* p : {static_cast<const RowMatrixX3f*>(&positions), static_cast<const RowMatrixX3f*>(nullptr)}) {
    Eigen::MatrixXd filled = values;
    extend_harmonically(triangles, known, p, {}, &filled);
    // With either weighting the grid's stencil is symmetric, so a linear function has zero Laplacian.
    CHECK((filled - truth).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("harmonic extension: with a decay length a strip held at 1 at one end decays as exp(-s/l)") {
  RowMatrixX3f positions;
  RowMatrixX3i triangles;
  const int W = 200, H = 20;  // 0.5 mm squares: 100 mm long (10 decay lengths: the far end does not matter)
  grid_mesh(W, H, 0.5f, &positions, &triangles);
  const Eigen::Index V = positions.rows();
  std::vector<std::uint8_t> known(V, 0);
  Eigen::MatrixXd values = Eigen::MatrixXd::Zero(V, 2);
  for (int y = 0; y <= H; ++y) {
    known[y * (W + 1)] = 1;
    values.row(y * (W + 1)) << 1.0, -4.0;
  }
  const double l = 10.0;
  extend_harmonically(triangles, known, &positions, {.decay_length_mm = l}, &values);
  const int middle = H / 2;
  for (double s : {5.0, 10.0, 20.0, 30.0}) {
    const int x = static_cast<int>(std::lround(s / 0.5));
    const double got = values(middle * (W + 1) + x, 0);
    CAPTURE(s);
    CHECK(got == doctest::Approx(std::exp(-s / l)).epsilon(0.03));
    CHECK(values(middle * (W + 1) + x, 1) == doctest::Approx(-4.0 * got));  // linear in the known values
  }
  // The maximum principle: nothing beyond the known values, and falling along the strip.
  CHECK(values.col(0).maxCoeff() <= 1.0 + 1e-12);
  CHECK(values.col(0).minCoeff() >= 0.0);
  for (int x = 1; x <= W; ++x) CHECK(values(middle * (W + 1) + x, 0) < values(middle * (W + 1) + x - 1, 0));
}

TEST_CASE("harmonic extension: a part with no known vertex gets 0 with a decay length and is refused without") {
  // Two separate triangles: the first has a known vertex, the second none.
  RowMatrixX3f positions(6, 3);
  positions << 0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 0, 0, 6, 0, 0, 5, 1, 0;
  RowMatrixX3i triangles(2, 3);
  triangles << 0, 1, 2, 3, 4, 5;
  const std::vector<std::uint8_t> known = {1, 0, 0, 0, 0, 0};
  Eigen::MatrixXd values = Eigen::MatrixXd::Constant(6, 1, 7.0);
  Eigen::MatrixXd screened = values;
  extend_harmonically(triangles, known, &positions, {.decay_length_mm = 2.0}, &screened);
  CHECK(screened(1, 0) > 0);
  CHECK(screened(1, 0) < 7.0);
  CHECK(screened.bottomRows(3).cwiseAbs().maxCoeff() == 0.0);
  CHECK_THROWS_WITH_AS(extend_harmonically(triangles, known, &positions, {}, &values),
                       doctest::Contains("3 unknown vertices lie in parts of the mesh with no known vertex"), Error);
  CHECK_THROWS_WITH_AS(extend_harmonically(triangles, known, nullptr, {.decay_length_mm = 2.0}, &values),
                       doctest::Contains("a decay length needs the vertices' positions"), Error);
  const std::vector<std::uint8_t> short_flags = {1, 0};
  CHECK_THROWS_WITH_AS(extend_harmonically(triangles, short_flags, &positions, {}, &values),
                       doctest::Contains("6 rows of values, 2 known flags"), Error);
}
