// The jaw's linearised rigid motion per mode (see jaw_motion.h).
#include "dense/jaw_motion.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "common/error.h"

namespace dh {
namespace {

// J(p) = [−[r]×  I] with r = p − c: the displacement of p under the twist (ω, t) is J(p) (ω; t).
Eigen::Matrix<double, 3, 6> twist_jacobian(const Eigen::Vector3d& r) {
  Eigen::Matrix<double, 3, 6> J;
  J << 0, r.z(), -r.y(), 1, 0, 0,  //
      -r.z(), 0, r.x(), 0, 1, 0,   //
      r.y(), -r.x(), 0, 0, 0, 1;
  return J;
}

Eigen::Vector3d view_coordinates(const FrontViewFrame& frame, const Eigen::Vector3d& p) {
  const Eigen::Vector2d xy = frame.project(p);
  return {xy.x(), xy.y(), frame.axis.normalized().dot(p)};
}

}  // namespace

Eigen::Matrix<double, 3, Eigen::Dynamic> JawMotion::point_modes(const Eigen::Vector3d& p) const {
  return twist_jacobian(p - pivot) * twist;
}

std::vector<int> chin_region(const RowMatrixX3f& mean, const std::vector<int>& mouth_loop, const FrontViewFrame& frame,
                             const JawRegionOptions& opt) {
  if (mouth_loop.empty()) return {};
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min, y_min = x_min, z_min = x_min;
  for (int v : mouth_loop) {
    const Eigen::Vector3d q = view_coordinates(frame, mean.row(v).transpose().cast<double>());
    x_min = std::min(x_min, q.x()), x_max = std::max(x_max, q.x());
    y_min = std::min(y_min, q.y()), z_min = std::min(z_min, q.z());
  }
  const double x_centre = 0.5 * (x_min + x_max), half = opt.half_width * (x_max - x_min);
  const double y_top = y_min - opt.below_mouth_mm, y_bottom = y_top - opt.chin_height_mm;
  std::vector<int> chin;
  for (Eigen::Index v = 0; v < mean.rows(); ++v) {
    const Eigen::Vector3d q = view_coordinates(frame, mean.row(v).transpose().cast<double>());
    if (q.y() <= y_top && q.y() >= y_bottom && std::abs(q.x() - x_centre) <= half && q.z() >= z_min - opt.behind_mm)
      chin.push_back(static_cast<int>(v));
  }
  return chin;
}

JawMotion fit_jaw_motion(const RowMatrixX3f& mean, const Eigen::MatrixXf& modes, const std::vector<int>& chin) {
  if (chin.size() < 6)
    throw Error("jaw motion: the chin region has " + std::to_string(chin.size()) +
                " vertices; a rigid motion needs at least 6 (is there a mouth opening with skin below it?)");
  JawMotion jaw;
  jaw.chin_vertices = chin;
  for (int v : chin) jaw.pivot += mean.row(v).transpose().cast<double>();
  jaw.pivot /= static_cast<double>(chin.size());
  // Normal equations Σ JᵀJ ξ_k = Σ Jᵀ Δ_k(v), one 6 × 6 matrix for every mode.
  const int q = static_cast<int>(modes.cols());
  Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(6, q);
  for (int v : chin) {
    const Eigen::Matrix<double, 3, 6> J = twist_jacobian(mean.row(v).transpose().cast<double>() - jaw.pivot);
    normal += J.transpose() * J;
    rhs += J.transpose() * modes.middleRows(3 * static_cast<Eigen::Index>(v), 3).cast<double>();
  }
  jaw.twist = normal.ldlt().solve(rhs);
  jaw.rigid_share.resize(q);
  for (int k = 0; k < q; ++k) {
    double total = 0, residual = 0;
    for (int v : chin) {
      const Eigen::Vector3d d = modes.block<3, 1>(3 * static_cast<Eigen::Index>(v), k).cast<double>();
      const Eigen::Vector3d fit = twist_jacobian(mean.row(v).transpose().cast<double>() - jaw.pivot) * jaw.twist.col(k);
      total += d.squaredNorm(), residual += (d - fit).squaredNorm();
    }
    jaw.rigid_share[k] = total > 0 ? 1.0 - residual / total : 1.0;
  }
  char line[200];
  std::snprintf(line, sizeof line, "jaw: %zu chin vertices; the rigid motion explains %.0f %% of the chin's displacement "
                "under mode 1, at least %.0f %% under every mode", chin.size(), 100 * jaw.rigid_share[0],
                100 * jaw.rigid_share.minCoeff());
  jaw.message = line;
  return jaw;
}

}  // namespace dh
