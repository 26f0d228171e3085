// Surface distance by Dijkstra over a mesh's edges (common/surface_distance.h).
#include <doctest/doctest.h>

#include <cmath>

#include "common/grid_mesh.h"
#include "common/surface_distance.h"

using namespace dh;
using dh::test::grid_mesh;

TEST_CASE("surface distance: along the edges of a grid, cut at the width") {
  RowMatrixX3f positions;
  RowMatrixX3i triangles;
  grid_mesh(6, 4, 1.f, &positions, &triangles);
  const auto index = [](int x, int y) { return y * 7 + x; };
  const std::vector<double> d = surface_distance(positions, triangles, {index(0, 0)}, 5.0);
  CHECK(d[index(0, 0)] == 0.0);
  CHECK(d[index(4, 0)] == doctest::Approx(4.0));                       // straight along the bottom row
  CHECK(d[index(3, 3)] == doctest::Approx(3 * std::sqrt(2.0)));        // along the diagonals
  CHECK(d[index(4, 2)] == doctest::Approx(2 * std::sqrt(2.0) + 2.0));  // diagonals, then straight
  CHECK(std::isinf(d[index(6, 0)]));                                   // 6 mm away: beyond the width
  // Two sources: each vertex takes the nearer.
  const std::vector<double> two = surface_distance(positions, triangles, {index(0, 0), index(6, 0)}, 100.0);
  CHECK(two[index(5, 0)] == doctest::Approx(1.0));
  CHECK(two[index(3, 0)] == doctest::Approx(3.0));
}
