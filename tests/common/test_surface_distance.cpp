// Surface distance by Dijkstra over a mesh's edges (common/surface_distance.h).
#include <doctest/doctest.h>

#include <cmath>

#include "common/surface_distance.h"

using namespace dh;

namespace {

// A W × H grid of 1 mm squares in the plane z = 0, each split along its diagonal (x, y) → (x+1, y+1).
void grid(int W, int H, RowMatrixX3f* positions, RowMatrixX3i* triangles) {
  positions->resize((W + 1) * (H + 1), 3);
  for (int y = 0; y <= H; ++y)
    for (int x = 0; x <= W; ++x) positions->row(y * (W + 1) + x) << static_cast<float>(x), static_cast<float>(y), 0.f;
  triangles->resize(2 * W * H, 3);
  int t = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int a = y * (W + 1) + x, b = a + 1, c = a + W + 1, d = c + 1;
      triangles->row(t++) << a, b, d;
      triangles->row(t++) << a, d, c;
    }
}

}  // namespace

TEST_CASE("surface distance: along the edges of a grid, cut at the width") {
  RowMatrixX3f positions;
  RowMatrixX3i triangles;
  grid(6, 4, &positions, &triangles);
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
