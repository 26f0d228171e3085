// Temporal smoothing of per-frame rigid head poses. A per-frame least-squares fit of a dozen head markers
// with ~0.2 mm noise leaves ~0.1 deg of independent rotation jitter per frame; the head itself moves
// smoothly at 120 Hz, so a local polynomial fit of the pose over a window of frames (Savitzky–Golay style,
// weighted, on unevenly spaced frames) removes most of the jitter while following the motion. Without it
// the jitter leaks into the aligned data and the PCA learns it as modes
// (tests/sparse/test_sample_holdout.cpp).
//
// Per frame t, over the poses of frames s with |s − t| ≤ W (missing frames are simply absent from the fit):
//   rotation:    the unit quaternions q_s (signs made consistent along the sequence) are fitted component
//                by component by a polynomial of degree `degree` in (s − t), weights w_s, and the value at
//                s = t is normalised. (The quaternion of a smoothly moving head is a smooth curve; fitting
//                its components is as accurate as fitting rotation vectors and needs no log per pair.)
//   translation: the capture-space position of the head-frame point `centre` (near the rigid markers'
//                centroid), x_s = R_sᵀ (centre − t_s), fitted the same way; t̂_t = centre − R̂_t x̂(t).
//                Smoothing that point rather than t_s keeps rotation noise out of the translation.
// The degree drops where the window holds too few frames (sequence ends, gaps); a frame alone in its window
// keeps its pose.
//
// Window choice: W fixed, or automatic (half_window < 0): the W among a few candidates (4 … max_half_window)
// that minimises the leave-one-out cross-validation error of the rotation fit,
//   CV(W) = Σ_t w_t ‖q_t − q̂_t‖² / (1 − l_tt)²      (l_tt: the weight of frame t in its own fit),
// which trades the noise the window removes against the motion it would smooth away: a slowly moving head
// gets a wide window, a fast one a narrow window.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace dh {

struct PoseSmoothingOptions {
  int half_window = -1;      // W, frames on each side: 0 = off, < 0 = automatic (cross-validation)
  int degree = 4;            // local polynomial degree
  int max_half_window = 64;  // largest W the automatic choice considers
};

struct PoseSmoothingResult {
  std::vector<Eigen::Matrix3d> rotation;  // same order as the input
  std::vector<Eigen::Vector3d> translation;
  int half_window = 0;           // W used
  std::vector<int> candidates;   // automatic choice: the W tried …
  std::vector<double> cv_score;  // … and their cross-validation error (smaller is better)
  double change_median_deg = 0, change_max_deg = 0;  // angle between each input and smoothed rotation
  double change_median_mm = 0, change_max_mm = 0;    // shift of `centre` between input and smoothed pose
};

// frames: increasing frame indices of the poses (rotation[k], translation[k] belong to frames[k]); poses map
// capture → head frame (head = R · capture + t). weight: per pose, > 0 (e.g. visible rigid markers).
// Deterministic whatever `threads`.
PoseSmoothingResult smooth_rigid_poses(const std::vector<int>& frames,
                                       const std::vector<Eigen::Matrix3d>& rotation,
                                       const std::vector<Eigen::Vector3d>& translation,
                                       const std::vector<double>& weight, const Eigen::Vector3d& centre,
                                       const PoseSmoothingOptions& options, int threads = 0);

}  // namespace dh
