// Head poses re-estimated from every marker, with the sparse modes as the face's deformation model (issue
// 13: a few rigid markers, e.g. 5 on the forehead, give poses whose noise the PCA learns as modes).
//
// Per frame, with the capture positions y_j of its observed markers j, minimise over the pose (R, t) and
// the mode coefficients α
//     Σ_j w_j ‖R y_j + t − (x̄_j + U_j α)‖² + λ Σ_k α_k² / σ_k²,
// alternating: α by weighted least squares given the pose, then the pose by weighted Procrustes of the
// y_j onto the model's prediction x̄_j + U_j α. The weights say how far the model's prediction of a marker
// can be trusted to pin the pose: w_j = 1 / (r_j² + μ m_j² + floor²), r_j² its mean squared residual over
// the frames under the first model, m_j² = Σ_k σ_k² ‖U_jk‖² the variance of its modelled motion: the skull
// and the face's stiff parts carry the pose, the lips and the jaw little. The refined poses are then
// smoothed over time as the rigid fits are (pose_smoothing.h).
//
// Measured on the sample's face with 5 rigid markers on the forehead (tests/sparse/test_sample_holdout.cpp),
// the modes' unexplained variance of the true motion against the oracle's after 3 passes: μ = 0 / 0.01 /
// 0.04 / 0.1 / 1: 1.63 / 1.55 / 1.52 / 1.70 / 2.03x (rigid fits alone 2.79x). The prior λ on α: λ = 1 lets
// the pose take some of the face's deformation, and repeated passes drift (passes 1 / 2 / 3 / 5, μ = 0:
// 1.89 / 1.80 / 2.14 / 2.97x; λ = 10: 10x); λ = 1e-4 converges slowly (2.19x after 8 passes); λ = 0.2 / 0.3
// with μ = 0.04: 1.73 / 1.52x after 3 passes, 1.50 / 1.54x after 5. (These with the refined poses'
// smoothing window cross-validated on them; compute_sparse_modes now smooths them over the rigid fits'
// window instead: 1.44x at μ = 0.04, λ = 0.3, 3 passes.)
#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/marker_sequence.h"
#include "sparse/pose_smoothing.h"

namespace dh {

struct ModelHeadMotionOptions {
  int iterations = 3;              // pose / α alternations per frame
  double coefficient_prior = 0.3;  // λ above (units: one marker of weight 1 per σ_k)
  double weight_floor_mm = 0.1;    // floor of a marker's residual in its weight
  double motion_weight = 0.04;     // μ above
  PoseSmoothingOptions smoothing;  // half_window 0 = the refined poses as they are
  int threads = 0;
};

struct ModelHeadMotionResult {
  std::vector<Eigen::Matrix3d> rotation;  // per frame of the input (same order): head = R · capture + t
  std::vector<Eigen::Vector3d> translation;
  Eigen::VectorXd marker_weight;          // per model marker: w_j
  double change_median_deg = 0, change_max_deg = 0;  // refined pose against the input pose
};

// frames: the input frame of each pose; rotation/translation: their current poses (capture → head);
// keep: the input marker of each model marker; mean (3M), modes (3M × q), sigma (q): the sparse model in
// that head frame.
ModelHeadMotionResult refine_head_motion_with_model(const MarkerSequence& markers, const std::vector<int>& frames,
                                                    const std::vector<Eigen::Matrix3d>& rotation,
                                                    const std::vector<Eigen::Vector3d>& translation,
                                                    const std::vector<int>& keep, const Eigen::VectorXd& mean,
                                                    const Eigen::MatrixXd& modes, const Eigen::VectorXd& sigma,
                                                    const ModelHeadMotionOptions& options = {});

}  // namespace dh
