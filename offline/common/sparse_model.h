// SparseModel: the speech modes of the marker set (paper §3), what `densehead sparse` computes and the
// dense stage builds on. A sparse shape is  X = mean + modes · α  (paper eq. 2), in the head frame, mm.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/linear_shape.h"

namespace dh {

using SparseTriangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;  // F × 3 marker indices

struct SparseModel {
  std::vector<std::string> labels;  // N markers (rigid HEAD* markers included)
  double rate_hz = 120.0;
  Eigen::VectorXd mean;                     // 3N: x0 y0 z0 x1 …, mm, head frame
  Eigen::MatrixXd modes;                    // 3N × q, orthonormal columns, sorted by variance
  Eigen::VectorXd sigma;                    // q, standard deviation of each coefficient α_k (mm)
  Eigen::VectorXd explained_variance;       // q, fraction of the total variance each mode explains
  std::vector<int> rigid_markers;           // indices of the markers that define the head frame
  Eigen::MatrixX3d rigid_reference;         // |rigid_markers| × 3, their reference configuration (mm)
  std::vector<int> always_observed;         // R: markers seen in every aligned frame
  Eigen::VectorXd observation_rate;         // N, fraction of frames each marker was seen in
  SparseTriangles triangles;                // sparse triangulation (dense stage)

  int marker_count() const { return static_cast<int>(labels.size()); }
  int mode_count() const { return static_cast<int>(modes.cols()); }
  // Shape for coefficients α (q): N × 3 positions.
  Eigen::MatrixX3d shape(const Eigen::VectorXd& alpha) const {
    const Eigen::VectorXd x = linear_shape(mean, modes, alpha);
    return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(x.data(),
                                                                                          marker_count(), 3);
  }
};

}  // namespace dh
