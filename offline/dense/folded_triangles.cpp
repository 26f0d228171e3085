#include "dense/folded_triangles.h"

#include <Eigen/Geometry>

namespace dh {

int folded_triangle_count(const RowMatrixX3f& mean, const RowMatrixX3i& triangles, const Eigen::MatrixXf& modes,
                          const Eigen::VectorXd& alpha) {
  const Eigen::VectorXf motion = modes * alpha.cast<float>();  // 3V
  auto corner = [&](Eigen::Index f, int c, bool moved) {
    const int v = triangles(f, c);
    Eigen::Vector3d p = mean.row(v).transpose().cast<double>();
    if (moved) p += motion.segment<3>(3 * v).cast<double>();
    return p;
  };
  auto normal = [&](Eigen::Index f, bool moved) {
    const Eigen::Vector3d a = corner(f, 0, moved), b = corner(f, 1, moved), c = corner(f, 2, moved);
    return Eigen::Vector3d((b - a).cross(c - a));
  };
  int folded = 0;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d before = normal(f, false);
    if (before.squaredNorm() > 0 && before.dot(normal(f, true)) < 0) ++folded;
  }
  return folded;
}

}  // namespace dh
