// A mesh's edge graph (see mesh_adjacency.h).
#include "common/mesh_adjacency.h"

#include <algorithm>

namespace dh {

std::vector<std::vector<int>> vertex_neighbours(const RowMatrixX3i& triangles, Eigen::Index vertex_count) {
  std::vector<std::vector<int>> neighbours(static_cast<size_t>(vertex_count));
  // Each list sized once (two entries per edge of its triangles, before the duplicates go): grown by
  // push_back, a 100 k-vertex scan's lists cost half a million allocations.
  std::vector<int> slots(static_cast<size_t>(vertex_count), 0);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int e = 0; e < 3; ++e) slots[triangles(f, e)] += 2;
  for (size_t v = 0; v < slots.size(); ++v) neighbours[v].reserve(slots[v]);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int e = 0; e < 3; ++e) {
      const int a = triangles(f, e), b = triangles(f, (e + 1) % 3);
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
    }
  for (std::vector<int>& nb : neighbours) {
    std::sort(nb.begin(), nb.end());
    nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
  }
  return neighbours;
}

}  // namespace dh
