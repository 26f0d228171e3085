// rigid_procrustes (common/dense_decompositions.h; Umeyama 1991 without scale), as Eigen's own Umeyama test
// does it: a known rigid transform is applied to random points, recovered from the two point sets, and the
// error bounded by a small multiple of machine epsilon (relative to the points' size).
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <limits>
#include <random>

#include "common/dense_decompositions.h"

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));  // normalised Gaussian: uniform on SO(3)
  q.normalize();
  return q.toRotationMatrix();
}

}  // namespace

TEST_CASE("rigid_procrustes recovers a known rotation and translation within a few ε") {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_rotation = 0, worst_translation = 0, worst_residual = 0;  // in units of ε
  for (int trial = 0; trial < 50; ++trial) {
    const int k = 3 + trial * 7 % 200;            // 3 … 199 points
    const double size = trial % 2 ? 100.0 : 1.0;  // mm-sized and unit-sized clouds
    const Eigen::Matrix3Xd src = size * Eigen::Matrix3Xd::NullaryExpr(3, k, [&] { return u(rng); });
    const Eigen::Matrix3d R = random_rotation(rng);
    const Eigen::Vector3d t = 10 * size * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Matrix3Xd dst = (R * src).colwise() + t;

    const Eigen::Matrix4d m = dh::rigid_procrustes(src, dst);
    const Eigen::Matrix3d R_fit = m.topLeftCorner<3, 3>();
    const Eigen::Vector3d t_fit = m.topRightCorner<3, 1>();
    CHECK(m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)));
    CHECK(R_fit.determinant() == doctest::Approx(1.0).epsilon(1e-12));
    const double rotation = (R_fit - R).cwiseAbs().maxCoeff() / kEps;
    const double translation = (t_fit - t).cwiseAbs().maxCoeff() / (kEps * t.norm());
    const double residual = ((R_fit * src).colwise() + t_fit - dst).norm() / (kEps * dst.norm());
    worst_rotation = std::max(worst_rotation, rotation);
    worst_translation = std::max(worst_translation, translation);
    worst_residual = std::max(worst_residual, residual);
    INFO("trial ", trial, ": ", k, " points");
    CHECK(rotation < 64);
    CHECK(translation < 64);
    CHECK(residual < 16);  // Eigen's Umeyama test bound
  }
  std::printf(
      "rigid_procrustes: worst error over 50 transforms: rotation %.1f ε, translation %.1f ε (relative), "
      "residual %.1f ε (relative)\n",
      worst_rotation, worst_translation, worst_residual);
}

TEST_CASE("rigid_procrustes returns a rotation, never a reflection, for mirrored points") {
  // dst = a mirror image of src: the best proper rotation, not the reflection that would fit exactly.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Matrix3Xd src = Eigen::Matrix3Xd::NullaryExpr(3, 20, [&] { return u(rng); });
  Eigen::Matrix3Xd dst = src;
  dst.row(0) *= -1;
  const Eigen::Matrix4d m = dh::rigid_procrustes(src, dst);
  CHECK(m.topLeftCorner<3, 3>().determinant() == doctest::Approx(1.0).epsilon(1e-12));
  CHECK((m.topLeftCorner<3, 3>().transpose() * m.topLeftCorner<3, 3>()).isIdentity(1e-12));
}
