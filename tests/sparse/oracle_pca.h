// The oracle the sparse tests compare with: classical PCA of complete, noise-free marker frames.
#pragma once

#include <Eigen/Core>

#include "common/dense_decompositions.h"

namespace dh::test {

struct LinearModel {
  Eigen::VectorXd mean;   // 3N
  Eigen::MatrixXd modes;  // 3N × q
};

// Classical PCA of a complete T × 3N matrix (double), q leading modes.
inline LinearModel classical_pca(const Eigen::MatrixXd& X, int q) {
  LinearModel m;
  m.mean = X.colwise().mean().transpose();
  const Eigen::MatrixXd centred = X.rowwise() - m.mean.transpose();
  // Covariance, lower triangle only (what the solver reads): half the products of centredᵀ·centred.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(X.cols(), X.cols());
  C.selfadjointView<Eigen::Lower>().rankUpdate(centred.transpose(), 1.0 / static_cast<double>(X.rows()));
  m.modes = symmetric_eigen(C).vectors.rightCols(q).rowwise().reverse();
  return m;
}

}  // namespace dh::test
