// Surface distance by Dijkstra (see surface_distance.h).
#include "common/surface_distance.h"

#include <functional>
#include <limits>
#include <queue>
#include <utility>

namespace dh {

std::vector<double> surface_distance(const RowMatrixX3f& positions, const RowMatrixX3i& triangles,
                                     const std::vector<int>& sources, double width) {
  const Eigen::Index V = positions.rows();
  std::vector<std::vector<std::pair<int, double>>> edges(V);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int e = 0; e < 3; ++e) {
      const int a = triangles(f, e), b = triangles(f, (e + 1) % 3);
      const double length = (positions.row(a) - positions.row(b)).cast<double>().norm();
      edges[a].emplace_back(b, length), edges[b].emplace_back(a, length);
    }
  std::vector<double> distance(V, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  for (int v : sources) distance[v] = 0, heap.emplace(0.0, v);
  while (!heap.empty()) {
    const auto [dv, v] = heap.top();
    heap.pop();
    if (dv > distance[v]) continue;
    for (const auto& [u, length] : edges[v])
      if (dv + length < distance[u] && dv + length <= width) distance[u] = dv + length, heap.emplace(dv + length, u);
  }
  return distance;
}

}  // namespace dh
