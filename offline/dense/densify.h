// Densification (paper §4.1, eq. 3): dense mean and dense modes from physically matched visemes.
//
//   X_i^dense ≈ X̄^dense + Σ_k β_{i,k} u_k^dense,   i = 1..d                               (eq. 3)
//
// with β_i = α_i, the viseme's sparse coefficients from its fit (eq. 4; the paper's "fair least-squares
// solution"). Per dense vertex the unknowns are its mean and its q mode vectors: a (q+1)-column least
// squares over the visemes where the transfer found the vertex (3 right-hand sides). A vertex seen in
// fewer than `min_visemes` visemes, or outside the sparse coverage, is not solved: it keeps the reference
// position with zero modes, and the solved displacement (mean − reference, modes) fades to zero across
// the border over `falloff_width` mm of surface distance, so a deformed face has no seam or tear.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "dense/normal_transfer.h"

namespace dh {

struct DensifyOptions {
  int min_visemes = 0;             // 0 = q + 2 (one more than the unknowns, so a residual exists)
  double falloff_width = 10.0;     // mm of surface distance from the solved region to zero displacement
  int smoothing_iterations = 10;   // smoothing of the extended displacement across the border band
  int refinement_iterations = 0;   // alternate β (per viseme) and dense modes this many times (0 = β = α)
  double ridge = 1e-8;             // relative Tikhonov term on the modes (keeps a rank-poor vertex finite)
};

struct DensifyResult {
  Eigen::MatrixX3d mean;                 // V × 3, head frame, mm
  Eigen::MatrixXd modes;                 // 3V × q: rows 3v..3v+2 = vertex v, mm per unit of α_k
  std::vector<int> viseme_count;         // V: visemes where the vertex was present
  std::vector<std::uint8_t> solved;      // V: least squares solved (≥ min_visemes)
  Eigen::VectorXd weight;                // V: 1 solved, fall-off in (0,1) across the border band, 0 beyond
  Eigen::MatrixXd beta;                  // d × q: coefficients used (α, or refined)
  std::vector<double> residual_history;  // RMS fit residual over present entries (mm), per pass
  int solved_count = 0;
};

// matched: the transfer's output (d visemes over the reference's V vertices); alpha: d × q fitted sparse
// coefficients; reference: the reference scan in the head frame (positions V × 3, triangles).
DensifyResult densify(const MatchedVisemes& matched, const Eigen::MatrixXd& alpha, const RowMatrixX3f& reference,
                      const RowMatrixX3i& triangles, const DensifyOptions& options = {});

// Dense shape for coefficients α: mean + modes·α (V × 3).
Eigen::MatrixX3d dense_shape(const DensifyResult& model, const Eigen::VectorXd& alpha);

}  // namespace dh
