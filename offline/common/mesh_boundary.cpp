// Boundary loops (see mesh_boundary.h).
#include "common/mesh_boundary.h"

#include <algorithm>
#include <cstdint>
#include <utility>

namespace dh {

// Directed edges as sorted 64-bit keys (a << 32 | b): a twin is a binary search away. The transfer calls
// this once per viseme scan (~65 k edges); a std::map of pairs cost several times more.
std::vector<BoundaryLoop> boundary_loops(const RowMatrixX3i& triangles, int vertex_count) {
  auto key = [](int a, int b) { return static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32 | static_cast<std::uint32_t>(b); };
  std::vector<std::pair<std::uint64_t, int>> edges;  // directed edge -> triangle
  edges.reserve(static_cast<size_t>(triangles.rows()) * 3);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int j = 0; j < 3; ++j) edges.emplace_back(key(triangles(f, j), triangles(f, (j + 1) % 3)), static_cast<int>(f));
  // By key, then triangle: of repeated directed edges (a non-manifold mesh) the last triangle counts, as it
  // always did.
  std::sort(edges.begin(), edges.end());
  auto has = [&](std::uint64_t k) {
    const auto it = std::lower_bound(edges.begin(), edges.end(), k, [](const auto& e, std::uint64_t v) { return e.first < v; });
    return it != edges.end() && it->first == k;
  };
  std::vector<std::pair<int, int>> next(vertex_count, {-1, -1});  // a -> (b, triangle) along boundary edges
  for (size_t i = 0; i < edges.size(); ++i) {
    if (i + 1 < edges.size() && edges[i + 1].first == edges[i].first) continue;  // the last of a repeat
    const int a = static_cast<int>(edges[i].first >> 32), b = static_cast<int>(edges[i].first & 0xffffffffu);
    if (!has(key(b, a))) next[a] = {b, edges[i].second};  // ascending b: the largest wins, as it always did
  }
  std::vector<BoundaryLoop> loops;
  std::vector<char> used(vertex_count, 0);
  for (int start = 0; start < vertex_count; ++start) {  // ascending: deterministic loop order
    if (used[start] || next[start].first < 0) continue;
    BoundaryLoop loop;
    int v = start;
    while (!used[v] && next[v].first >= 0) {
      used[v] = 1;
      loop.vertices.push_back(v);
      loop.edge_triangles.push_back(next[v].second);
      v = next[v].first;
    }
    if (v == start) loops.push_back(std::move(loop));  // closed cycles only
  }
  return loops;
}

}  // namespace dh
