// The face's hindmost surface from the front (see face_depth.h).
#include "dense/face_depth.h"

#include <cmath>

namespace dh {

FaceDepth::FaceDepth(const DenseModel& face, const FrontViewFrame& view, const ViewBox& box, double radius) : view_(view) {
  const Eigen::MatrixX3d mean = face.mean.positions.cast<double>();
  for (int k = -1; k < face.mode_count(); ++k)
    for (int sign : {-1, 1}) {
      if (k < 0 && sign > 0) continue;  // the mean once
      Eigen::MatrixX3d shape = mean;
      if (k >= 0)
        for (Eigen::Index v = 0; v < shape.rows(); ++v)
          shape.row(v) += sign * radius * face.sigma[k] * face.position_modes.block<3, 1>(3 * v, k).cast<double>().transpose();
      const FrontView fv = render_front_view(shape, face.mean.triangles, view, box, kPixelMm);
      if (hindmost_.depth.empty()) hindmost_ = fv;
      for (size_t i = 0; i < fv.depth.size(); ++i)
        if (fv.depth[i] > -1e30f && (hindmost_.depth[i] <= -1e30f || fv.depth[i] < hindmost_.depth[i])) hindmost_.depth[i] = fv.depth[i];
    }
}

Eigen::Vector3d FaceDepth::behind(const Eigen::Vector3d& p, double margin) const {
  const Eigen::Vector2d xy = view_.project(p);
  const int x = static_cast<int>(std::floor((xy.x() - hindmost_.box.x_min) / kPixelMm));
  const int y = static_cast<int>(std::floor((hindmost_.box.y_max - xy.y()) / kPixelMm));
  if (x < 0 || y < 0 || x >= hindmost_.width || y >= hindmost_.height) return p;
  const float d = hindmost_.depth[static_cast<size_t>(y) * hindmost_.width + x];
  const Eigen::Vector3d axis = view_.axis.normalized();
  const double excess = axis.dot(p) - (d - margin);
  return d > -1e30f && excess > 0 ? Eigen::Vector3d(p - excess * axis) : p;
}

}  // namespace dh
