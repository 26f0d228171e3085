#include "common/linear_shape.h"

namespace dh {

Eigen::VectorXd linear_shape(const Eigen::VectorXd& mean, const Eigen::MatrixXd& modes,
                             const Eigen::VectorXd& alpha) {
  return mean + modes * alpha;
}

Eigen::MatrixX3d linear_shape(const Eigen::MatrixX3d& mean, const Eigen::MatrixXd& modes,
                              const Eigen::VectorXd& alpha) {
  const Eigen::VectorXd flat = modes * alpha;
  Eigen::MatrixX3d x = mean;
  for (Eigen::Index v = 0; v < x.rows(); ++v) x.row(v) += flat.segment<3>(3 * v).transpose();
  return x;
}

Eigen::Vector3d linear_shape_point(const Eigen::VectorXd& mean, const Eigen::MatrixXd& modes,
                                   const Eigen::VectorXd& alpha, int i) {
  Eigen::Vector3d p = mean.segment<3>(3 * i);
  if (modes.cols() > 0) p += modes.middleRows<3>(3 * i) * alpha;
  return p;
}

Eigen::Vector3d linear_shape_point(const Eigen::MatrixX3d& mean, const Eigen::MatrixXd& modes,
                                   const Eigen::VectorXd& alpha, int i) {
  Eigen::Vector3d p = mean.row(i).transpose();
  if (modes.cols() > 0) p += modes.middleRows<3>(3 * static_cast<Eigen::Index>(i)) * alpha;
  return p;
}

}  // namespace dh
