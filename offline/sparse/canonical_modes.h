// Canonical form of a linear shape model  x ≈ mean + basis · α  (paper eq. 2), so that mode k means the same
// thing on every run: PCA with missing data (EM) finds the principal subspace but not a particular basis
// of it. Within the subspace the coefficient covariance is re-diagonalised:
//   basis = Q R (thin QR),  α̃ = R α,  cov(α̃) = V Λ Vᵀ (Λ descending)
//   modes = Q V (orthonormal, sorted by variance),  α' = Vᵀ R (α − ᾱ),  mean' = mean + basis ᾱ,
//   σ_k = sqrt(Λ_k),  sign of mode k: its entry of largest magnitude is positive (the first such entry on
//   a tie).
#pragma once

#include <Eigen/Core>

namespace dh {

struct CanonicalModes {
  Eigen::VectorXd mean;       // D
  Eigen::MatrixXd modes;      // D × q, orthonormal columns, σ descending
  Eigen::VectorXd sigma;      // q, standard deviation of α'_k (same units as the data)
  Eigen::MatrixXd transform;  // q × q: α' = transform · (α − offset)
  Eigen::VectorXd offset;     // q: ᾱ
};

// mean: D; basis: D × q (full column rank expected; a rank-deficient basis gives σ_k = 0 modes);
// alpha_mean: q, mean of α over the frames; alpha_covariance: q × q, covariance of α (divide by T).
CanonicalModes canonicalize_modes(const Eigen::VectorXd& mean, const Eigen::MatrixXd& basis,
                                  const Eigen::VectorXd& alpha_mean, const Eigen::MatrixXd& alpha_covariance);

}  // namespace dh
