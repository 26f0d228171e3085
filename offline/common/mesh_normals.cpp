#include "common/mesh_normals.h"

#include <Eigen/Geometry>
#include <algorithm>

#include "common/parallel_for.h"

namespace dh {

RowMatrixX3f triangle_normals(const RowMatrixX3f& positions, const RowMatrixX3i& triangles) {
  RowMatrixX3f normals(triangles.rows(), 3);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3f a = positions.row(triangles(f, 0)), b = positions.row(triangles(f, 1)),
                          c = positions.row(triangles(f, 2));
    const Eigen::Vector3f n = (b - a).cross(c - a);
    const float length = n.norm();
    normals.row(f) = length > 0 ? Eigen::RowVector3f(n.transpose() / length) : Eigen::RowVector3f::Zero();
  }
  return normals;
}

namespace {
using RowMatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

// Σ over incident triangles of the unnormalised face normal, per vertex, in double.
template <class Positions>
RowMatrixX3d area_normal_sums(const Positions& positions, const RowMatrixX3i& triangles) {
  RowMatrixX3d sum = RowMatrixX3d::Zero(positions.rows(), 3);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d a = positions.row(triangles(f, 0)).template cast<double>().transpose();
    const Eigen::Vector3d b = positions.row(triangles(f, 1)).template cast<double>().transpose();
    const Eigen::Vector3d c = positions.row(triangles(f, 2)).template cast<double>().transpose();
    const Eigen::RowVector3d area_normal = (b - a).cross(c - a).transpose();  // |.| = 2 × area
    for (int k = 0; k < 3; ++k) sum.row(triangles(f, k)) += area_normal;
  }
  return sum;
}
}  // namespace

RowMatrixX3f vertex_normals(const RowMatrixX3f& positions, const RowMatrixX3i& triangles) {
  const RowMatrixX3d sum = area_normal_sums(positions, triangles);
  RowMatrixX3f normals(positions.rows(), 3);
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    const double length = sum.row(v).norm();
    normals.row(v) = length > 0 ? Eigen::RowVector3f((sum.row(v) / length).cast<float>())
                                : Eigen::RowVector3f::Zero();
  }
  return normals;
}

Eigen::MatrixX3d vertex_normals(const Eigen::MatrixX3d& positions, const RowMatrixX3i& triangles) {
  Eigen::MatrixX3d normals = area_normal_sums(positions, triangles);
  for (Eigen::Index v = 0; v < normals.rows(); ++v) {
    const double length = normals.row(v).norm();
    if (length > 0) normals.row(v) /= length;
  }
  return normals;
}

Eigen::MatrixXf secant_normal_modes(const RowMatrixX3f& mean, const RowMatrixX3i& triangles,
                                    const Eigen::MatrixXf& modes, const Eigen::VectorXd& sigma, int threads) {
  const Eigen::Index V = mean.rows();
  const int q = static_cast<int>(modes.cols());
  Eigen::MatrixXf normal_modes(3 * V, q);
  parallel_for(q, threads, [&](int k) {
    const float s = static_cast<float>(std::max(1e-6, sigma[k]));
    RowMatrixX3f plus = mean, minus = mean;
    for (Eigen::Index v = 0; v < V; ++v) {
      const Eigen::RowVector3f delta = s * modes.block<3, 1>(3 * v, k).transpose();
      plus.row(v) += delta;
      minus.row(v) -= delta;
    }
    const RowMatrixX3f np = vertex_normals(plus, triangles), nm = vertex_normals(minus, triangles);
    for (Eigen::Index v = 0; v < V; ++v)
      normal_modes.block<3, 1>(3 * v, k) = ((np.row(v) - nm.row(v)) / (2 * s)).transpose();
  });
  return normal_modes;
}

}  // namespace dh
