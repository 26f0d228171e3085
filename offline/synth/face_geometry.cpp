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

std::vector<std::vector<int>> vertex_triangles(const RowMatrixX3i& triangles, int vertex_count) {
  std::vector<std::vector<int>> vt(vertex_count);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int j = 0; j < 3; ++j) vt[triangles(f, j)].push_back(static_cast<int>(f));
  return vt;
}

MouthOpening find_mouth_opening(const RowMatrixX3f& vertices, const std::vector<BoundaryLoop>& loops,
                                const Eigen::Vector3f& left_corner, const Eigen::Vector3f& right_corner) {
  auto nearest_on = [&](const BoundaryLoop& loop, const Eigen::Vector3f& p, double* distance) {
    int best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (int i = 0; i < static_cast<int>(loop.vertices.size()); ++i) {
      const double d = (vertices.row(loop.vertices[i]) - p.transpose()).norm();
      if (d < best_d) best_d = d, best = i;
    }
    if (distance) *distance = best_d;
    return best;
  };
  MouthOpening mouth;
  double mouth_distance = std::numeric_limits<double>::infinity();
  for (const auto& loop : loops) {
    double d = 0;
    nearest_on(loop, left_corner, &d);
    if (d < mouth_distance) mouth_distance = d, mouth.loop = &loop;
  }
  if (!mouth.loop || mouth_distance > 5.0) return {};
  const BoundaryLoop& loop = *mouth.loop;
  const int n = static_cast<int>(loop.vertices.size());
  const int left = nearest_on(loop, left_corner, nullptr), right = nearest_on(loop, right_corner, nullptr);
  if (left == right) return {};
  auto path = [&](int from, int to) {
    std::vector<int> p;
    for (int i = from;; i = (i + 1) % n) {
      p.push_back(i);
      if (i == to) break;
    }
    return p;
  };
  std::vector<int> from_left = path(left, right), from_right = path(right, left);
  auto mean_y = [&](const std::vector<int>& p) {
    double y = 0;
    for (int i : p) y += vertices(loop.vertices[i], 1);
    return y / static_cast<double>(p.size());
  };
  mouth.upper_runs_left_to_right = mean_y(from_left) > mean_y(from_right);
  mouth.upper = mouth.upper_runs_left_to_right ? from_left : from_right;
  mouth.lower = mouth.upper_runs_left_to_right ? from_right : from_left;
  return mouth;
}

}  // namespace dh::synth
