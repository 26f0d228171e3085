#include "dense/folded_triangles.h"

#include <Eigen/Geometry>

namespace dh {
namespace {

// Whether each triangle's normal on `mean` and on mean + motion point apart (F), and how many do.
template <class Mean, class Motion>
int fold_test(const Mean& mean, const RowMatrixX3i& triangles, const Motion& motion,
              std::vector<std::uint8_t>* mask) {
  auto corner = [&](Eigen::Index f, int c, bool moved) {
    const int v = triangles(f, c);
    Eigen::Vector3d p = mean.row(v).transpose().template cast<double>();
    if (moved) p += motion.template segment<3>(3 * v).template cast<double>();
    return p;
  };
  auto normal = [&](Eigen::Index f, bool moved) {
    const Eigen::Vector3d a = corner(f, 0, moved), b = corner(f, 1, moved), c = corner(f, 2, moved);
    return Eigen::Vector3d((b - a).cross(c - a));
  };
  int folded = 0;
  if (mask) mask->assign(triangles.rows(), 0);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d before = normal(f, false);
    if (before.squaredNorm() > 0 && before.dot(normal(f, true)) < 0) {
      ++folded;
      if (mask) (*mask)[f] = 1;
    }
  }
  return folded;
}

}  // namespace

int folded_triangle_count(const RowMatrixX3f& mean, const RowMatrixX3i& triangles,
                          const Eigen::MatrixXf& modes, const Eigen::VectorXd& alpha) {
  const Eigen::VectorXf motion = modes * alpha.cast<float>();  // 3V
  return fold_test(mean, triangles, motion, nullptr);
}

std::vector<std::uint8_t> folded_triangle_mask(const Eigen::MatrixX3d& mean, const RowMatrixX3i& triangles,
                                               const Eigen::MatrixXd& modes, const Eigen::VectorXd& alpha) {
  const Eigen::VectorXd motion = modes * alpha;  // 3V
  std::vector<std::uint8_t> mask;
  fold_test(mean, triangles, motion, &mask);
  return mask;
}

}  // namespace dh
