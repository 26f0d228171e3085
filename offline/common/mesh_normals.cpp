#include "common/mesh_normals.h"

#include <Eigen/Geometry>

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

RowMatrixX3f vertex_normals(const RowMatrixX3f& positions, const RowMatrixX3i& triangles) {
  using RowMatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  RowMatrixX3d sum = RowMatrixX3d::Zero(positions.rows(), 3);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d a = positions.row(triangles(f, 0)).cast<double>().transpose();
    const Eigen::Vector3d b = positions.row(triangles(f, 1)).cast<double>().transpose();
    const Eigen::Vector3d c = positions.row(triangles(f, 2)).cast<double>().transpose();
    const Eigen::RowVector3d area_normal = (b - a).cross(c - a).transpose();  // |.| = 2 × area
    for (int k = 0; k < 3; ++k) sum.row(triangles(f, k)) += area_normal;
  }
  RowMatrixX3f normals(positions.rows(), 3);
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    const double length = sum.row(v).norm();
    normals.row(v) = length > 0 ? Eigen::RowVector3f((sum.row(v) / length).cast<float>())
                                : Eigen::RowVector3f::Zero();
  }
  return normals;
}

}  // namespace dh
