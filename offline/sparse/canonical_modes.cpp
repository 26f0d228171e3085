// Canonical modes: see canonical_modes.h.
#include "sparse/canonical_modes.h"

#include <cmath>

#include "common/dense_decompositions.h"
#include "common/linear_shape.h"

namespace dh {

CanonicalModes canonicalize_modes(const Eigen::VectorXd& mean, const Eigen::MatrixXd& basis,
                                  const Eigen::VectorXd& alpha_mean, const Eigen::MatrixXd& alpha_covariance) {
  const Eigen::Index d = basis.rows();
  const Eigen::Index q = basis.cols();
  CanonicalModes out;
  out.offset = alpha_mean;
  out.mean = linear_shape(mean, basis, alpha_mean);  // the mean shape at the coefficients' mean

  const ThinQr qr = thin_qr(basis);
  const Eigen::MatrixXd& Q = qr.q;
  const Eigen::MatrixXd& R = qr.r;

  Eigen::MatrixXd cov = R * alpha_covariance * R.transpose();
  cov = 0.5 * (cov + cov.transpose());
  const SymmetricEigen eig = symmetric_eigen(cov);
  // Ascending; the model wants the largest variance first.
  Eigen::MatrixXd V = eig.vectors.rowwise().reverse();
  Eigen::VectorXd lambda = eig.values.reverse();

  out.modes = Q * V;
  out.transform = V.transpose() * R;
  out.sigma.resize(q);
  for (Eigen::Index k = 0; k < q; ++k) {
    out.sigma(k) = std::sqrt(std::max(lambda(k), 0.0));
    Eigen::Index best = 0;
    double best_abs = -1;
    for (Eigen::Index j = 0; j < d; ++j)
      if (std::abs(out.modes(j, k)) > best_abs) {
        best_abs = std::abs(out.modes(j, k));
        best = j;
      }
    if (out.modes(best, k) < 0) {
      out.modes.col(k) *= -1;
      out.transform.row(k) *= -1;
    }
  }
  return out;
}

}  // namespace dh
