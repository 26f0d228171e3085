// Openings of a face mesh (see face_openings.h).
#include "dense/face_openings.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dh {
namespace {

Eigen::Vector3d loop_centroid(const RowMatrixX3f& positions, const BoundaryLoop& loop) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int v : loop.vertices) c += positions.row(v).transpose().cast<double>();
  return c / static_cast<double>(loop.vertices.size());
}

}  // namespace

FaceOpenings find_face_openings(const RowMatrixX3f& positions, const RowMatrixX3i& triangles,
                                const Eigen::Vector3d& mouth_centre, const FrontViewFrame& frame,
                                const FaceOpeningOptions& opt) {
  FaceOpenings r;
  r.loops = boundary_loops(triangles, static_cast<int>(positions.rows()));
  const size_t n = r.loops.size();
  std::vector<double> extent(n, 0.0);
  std::vector<Eigen::Vector2d> centre(n);
  for (size_t l = 0; l < n; ++l) {
    const std::vector<int>& loop = r.loops[l].vertices;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
    double perimeter = 0, x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
    for (size_t i = 0; i < loop.size(); ++i) {
      const Eigen::Vector3f p = positions.row(loop[i]).transpose();
      lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      perimeter += (positions.row(loop[(i + 1) % loop.size()]) - positions.row(loop[i])).norm();
      const double x = frame.project(p.cast<double>()).x();
      x_min = std::min(x_min, x), x_max = std::max(x_max, x);
    }
    extent[l] = (hi - lo).norm();
    r.perimeter_mm.push_back(perimeter);
    r.width_mm.push_back(x_max - x_min);
    centre[l] = frame.project(loop_centroid(positions, r.loops[l]));
  }
  if (n == 0) return r;
  r.border = static_cast<int>(std::max_element(extent.begin(), extent.end()) - extent.begin());

  // The mouth: the opening nearest to where the face moves most.
  const Eigen::Vector2d mouth_view = frame.project(mouth_centre);
  double best = std::numeric_limits<double>::infinity();
  for (size_t l = 0; l < n; ++l) {
    if (static_cast<int>(l) == r.border || r.width_mm[l] < opt.min_mouth_mm) continue;
    const double d = (centre[l] - mouth_view).norm();
    if (d < best) best = d, r.mouth = static_cast<int>(l);
  }
  const Eigen::Vector2d mouth_at = r.mouth >= 0 ? centre[r.mouth] : mouth_view;

  // The eyes: the widest eye-sized opening above the mouth on each side of it.
  int left = -1, right = -1;
  for (size_t l = 0; l < n; ++l) {
    const int li = static_cast<int>(l);
    if (li == r.border || li == r.mouth || r.width_mm[l] < opt.min_eye_mm || r.width_mm[l] > opt.max_eye_mm) continue;
    if (centre[l].y() - mouth_at.y() < opt.min_eye_height_mm) continue;
    int& side = centre[l].x() < mouth_at.x() ? left : right;
    if (side < 0 || r.width_mm[l] > r.width_mm[side]) side = li;
  }
  if (left >= 0 && right >= 0) r.eyes = {left, right};

  for (size_t l = 0; l < n; ++l) {
    const int li = static_cast<int>(l);
    if (li == r.border || li == r.mouth || std::find(r.eyes.begin(), r.eyes.end(), li) != r.eyes.end()) continue;
    (r.perimeter_mm[l] <= opt.max_hole_perimeter_mm ? r.holes : r.left_open).push_back(li);
  }
  return r;
}

}  // namespace dh
