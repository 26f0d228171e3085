// A planar test mesh whose geometry is known: a W × H grid of `step` mm squares in the plane z = 0, vertex
// (x, y) at index y·(W+1) + x, each square split along its diagonal (x, y) → (x+1, y+1).
#pragma once

#include "common/mesh.h"

namespace dh::test {

inline void grid_mesh(int W, int H, float step, RowMatrixX3f* positions, RowMatrixX3i* triangles) {
  positions->resize((W + 1) * (H + 1), 3);
  for (int y = 0; y <= H; ++y)
    for (int x = 0; x <= W; ++x)
      positions->row(y * (W + 1) + x) << step * static_cast<float>(x), step * static_cast<float>(y), 0.f;
  triangles->resize(2 * W * H, 3);
  int t = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int a = y * (W + 1) + x, b = a + 1, c = a + W + 1, d = c + 1;
      triangles->row(t++) << a, b, d;
      triangles->row(t++) << a, d, c;
    }
}

}  // namespace dh::test
