// Dense decompositions shared by the offline stage and its tests: a symmetric eigendecomposition, a thin
// QR, singular values, and the rigid Procrustes fit. Thin wrappers over Eigen, compiled once here on purpose:
// each Eigen instantiation of them costs 3–15 s of compile time in every translation unit that spells it out
// (measured on the 2-core CI machine: SelfAdjointEigenSolver<MatrixXd> 6.5 s at -O3 and 15 s in the sanitizer
// build, umeyama 2.8 / 7.5 s), and seven files needed the first.
#pragma once

#include <Eigen/Core>

namespace dh {

struct SymmetricEigen {
  Eigen::VectorXd values;   // n, ascending
  Eigen::MatrixXd vectors;  // n × n, column k belongs to values[k]; empty when not asked for
};

// Eigendecomposition of the symmetric n × n matrix `a`; only its lower triangle is read.
SymmetricEigen symmetric_eigen(const Eigen::MatrixXd& a, bool with_vectors = true);

struct ThinQr {
  Eigen::MatrixXd q;  // m × n, orthonormal columns spanning those of a
  Eigen::MatrixXd r;  // n × n upper triangular, a = q r
};

// Householder QR of the m × n matrix `a` (m ≥ n), thin factors.
ThinQr thin_qr(const Eigen::MatrixXd& a);

// Singular values of the m × n matrix `a` (two-sided Jacobi SVD), min(m, n) of them, descending.
Eigen::VectorXd singular_values(const Eigen::MatrixXd& a);

// Least-squares rigid transform (rotation, translation; no scale) taking the points src onto dst (3 × k
// each, k ≥ 3, corresponding columns) as a homogeneous 4 × 4 matrix: Umeyama (1991) without scaling.
Eigen::Matrix4d rigid_procrustes(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst);

}  // namespace dh
