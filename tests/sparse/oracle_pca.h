// The oracle the sparse tests compare with: classical PCA of complete, noise-free marker frames; and the
// measure they compare by, the variance of the true marker motion a model's modes leave unexplained, in
// the model's own head frame.
#pragma once

#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/QR>

#include "common/dense_decompositions.h"
#include "sparse/sparse_modes.h"
#include "synth/sample_dataset.h"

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

// The variance of the truth's frames (T × 3N, already in the model's head frame) that the model's modes do
// not explain: Σ_t ‖(x_t − μ) − P(x_t − μ)‖² / T, P the orthogonal projector onto the modes' span.
inline double unexplained_variance(const Eigen::MatrixXd& truth, const Eigen::VectorXd& mean, const Eigen::MatrixXd& modes) {
  const Eigen::MatrixXd basis = Eigen::HouseholderQR<Eigen::MatrixXd>(modes).householderQ() *
                                Eigen::MatrixXd::Identity(modes.rows(), modes.cols());
  const Eigen::MatrixXd centred = truth.rowwise() - mean.transpose();
  const Eigen::MatrixXd residual = centred - (centred * basis) * basis.transpose();
  return residual.squaredNorm() / static_cast<double>(truth.rows());
}

// The truth's frames in a sparse result's head frame: when the head motion was compensated, that frame is
// the rigid markers' reference (found by Procrustes of their true head-frame positions onto it).
inline Eigen::MatrixXd truth_in_model_frame(const SampleDataset& ds, const SparseModesResult& r) {
  Eigen::Matrix4d G = Eigen::Matrix4d::Identity();
  const auto& rigid = r.head.rigid_markers;
  if (!rigid.empty()) {
    Eigen::Matrix3Xd src(3, rigid.size()), dst(3, rigid.size());
    for (size_t k = 0; k < rigid.size(); ++k) {
      src.col(k) = ds.markers_head.middleCols<3>(3 * rigid[k]).cast<double>().colwise().mean().transpose();
      dst.col(k) = r.head.reference.row(k).transpose();
    }
    G = rigid_procrustes(src, dst);
  }
  const Eigen::Index T = ds.markers_head.rows(), N = ds.markers_head.cols() / 3;
  Eigen::MatrixXd X(T, 3 * N);
  for (Eigen::Index t = 0; t < T; ++t)
    for (Eigen::Index i = 0; i < N; ++i)
      X.block<1, 3>(t, 3 * i) = (G.topLeftCorner<3, 3>() * ds.markers_head.block<1, 3>(t, 3 * i).transpose().cast<double>() +
                                 G.topRightCorner<3, 1>()).transpose();
  return X;
}

// The unexplained variance of a sparse result's modes against the oracle's (same q).
inline double ratio_to_oracle(const SampleDataset& ds, const SparseModesResult& r, int q) {
  REQUIRE(r.model.marker_count() == ds.markers.marker_count());  // nothing dropped: indices are the input's
  const Eigen::MatrixXd X = truth_in_model_frame(ds, r);
  const test::LinearModel oracle = classical_pca(X, q);
  return unexplained_variance(X, r.model.mean, r.model.modes) / unexplained_variance(X, oracle.mean, oracle.modes);
}

}  // namespace dh::test
