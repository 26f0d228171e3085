#include "synth/face_geometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <limits>
#include <map>
#include <unordered_map>

namespace dh::synth {

Eigen::VectorXd triangle_areas(const RowMatrixX3f& vertices, const RowMatrixX3i& triangles) {
  Eigen::VectorXd area(triangles.rows());
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d a = vertices.row(triangles(f, 0)).cast<double>().transpose(),
                          b = vertices.row(triangles(f, 1)).cast<double>().transpose(),
                          c = vertices.row(triangles(f, 2)).cast<double>().transpose();
    area[f] = 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

Eigen::Vector3d closest_point_barycentrics(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                           const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

SurfaceLocation closest_location(const RowMatrixX3f& vertices, const RowMatrixX3i& triangles,
                                 const Eigen::Vector3d& p, const std::vector<int>& candidates) {
  SurfaceLocation best;
  double best_d2 = std::numeric_limits<double>::infinity();
  const int n = candidates.empty() ? static_cast<int>(triangles.rows()) : static_cast<int>(candidates.size());
  for (int i = 0; i < n; ++i) {
    const int f = candidates.empty() ? i : candidates[i];
    const Eigen::Vector3d a = vertices.row(triangles(f, 0)).cast<double>().transpose(),
                          b = vertices.row(triangles(f, 1)).cast<double>().transpose(),
                          c = vertices.row(triangles(f, 2)).cast<double>().transpose();
    const Eigen::Vector3d bary = closest_point_barycentrics(p, a, b, c);
    const double d2 = (bary[0] * a + bary[1] * b + bary[2] * c - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best.triangle = f;
      best.bary = bary.cast<float>();
    }
  }
  return best;
}

std::vector<BoundaryLoop> boundary_loops(const RowMatrixX3i& triangles, int vertex_count) {
  std::map<std::pair<int, int>, int> edges;  // directed edge -> triangle
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int j = 0; j < 3; ++j) edges[{triangles(f, j), triangles(f, (j + 1) % 3)}] = static_cast<int>(f);
  std::unordered_map<int, std::pair<int, int>> next;  // a -> (b, triangle) along boundary edges
  for (const auto& [e, f] : edges)
    if (!edges.count({e.second, e.first})) next[e.first] = {e.second, f};
  std::vector<BoundaryLoop> loops;
  std::vector<char> used(vertex_count, 0);
  std::vector<int> starts;
  for (const auto& [a, bf] : next) starts.push_back(a);
  std::sort(starts.begin(), starts.end());  // deterministic loop order
  for (int start : starts) {
    if (used[start]) continue;
    BoundaryLoop loop;
    int v = start;
    while (!used[v] && next.count(v)) {
      used[v] = 1;
      loop.vertices.push_back(v);
      loop.edge_triangles.push_back(next[v].second);
      v = next[v].first;
    }
    if (v == start) loops.push_back(std::move(loop));  // closed cycles only
  }
  return loops;
}

std::vector<std::vector<int>> vertex_triangles(const RowMatrixX3i& triangles, int vertex_count) {
  std::vector<std::vector<int>> vt(vertex_count);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int j = 0; j < 3; ++j) vt[triangles(f, j)].push_back(static_cast<int>(f));
  return vt;
}

}  // namespace dh::synth
