// Dense decompositions compiled once (see dense_decompositions.h).
#include "common/dense_decompositions.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>

namespace dh {

SymmetricEigen symmetric_eigen(const Eigen::MatrixXd& a, bool with_vectors) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(
      a, with_vectors ? Eigen::ComputeEigenvectors : Eigen::EigenvaluesOnly);
  SymmetricEigen out;
  out.values = eig.eigenvalues();
  if (with_vectors) out.vectors = eig.eigenvectors();
  return out;
}

ThinQr thin_qr(const Eigen::MatrixXd& a) {
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  ThinQr out;
  out.q = qr.householderQ() * Eigen::MatrixXd::Identity(a.rows(), a.cols());
  out.r = qr.matrixQR().topRows(a.cols()).triangularView<Eigen::Upper>();
  return out;
}

Eigen::VectorXd singular_values(const Eigen::MatrixXd& a) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(a).singularValues();
}

Eigen::Matrix4d rigid_procrustes(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst) {
  return Eigen::umeyama(src, dst, /*with_scaling=*/false);
}

}  // namespace dh
