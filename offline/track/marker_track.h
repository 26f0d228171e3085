// Coefficient track from a new marker capture of the model's speaker: every frame brought into the model's
// head frame (head-motion compensation onto the model's rigid reference), then its coefficients α by least
// squares on the markers observed in that frame, with the model's σ as a Gaussian prior:
//
//   α_t = argmin_α Σ_{i observed at t} |x̄_i + M_i α − x_ti|² + ν² Σ_k α_k² / σ_k²          (ν: marker noise,
//   mm)
//       = (Σ_i M_iᵀM_i + ν² diag(σ⁻²))⁻¹ Σ_i M_iᵀ (x_ti − x̄_i)
//
// (x̄_i, M_i: rows 3i…3i+2 of the sparse model's mean and modes, sparse_model.h). The prior is the MAP
// estimate under α ~ N(0, diag σ²) and isotropic noise ν: frames that lose many lip markers fall back
// towards the mean instead of following the few markers left. Σ_i M_iᵀM_i is formed as the all-marker sum
// minus the missing markers' terms, so a frame costs O(N·q + missing·q²).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/marker_sequence.h"
#include "common/sparse_model.h"
#include "sparse/head_motion.h"
#include "track/track.h"

namespace dh {

struct MarkerTrackOptions {
  double noise_mm = 0.2;  // ν; 0 = plain least squares (no prior)
  HeadAlignmentOptions head;
};

struct MarkerTrackResult {
  Track track;                             // one row per aligned frame, time = frame / rate
  std::vector<int> frames;                 // input frame index of each row
  std::vector<int> excluded_frames;        // fewer than 3 rigid markers visible
  Eigen::VectorXd residual_rms;            // per row: RMS (mm) of the observed markers about the fitted shape
  Eigen::VectorXi missing;                 // per row: model markers not observed (rigid ones excluded)
  std::vector<std::string> absent_labels;  // model markers the capture does not have at all
  double rigid_fit_rms_mm = 0;  // the capture's rigid reference against the model's (Procrustes RMS)
  HeadAlignmentResult head;
  // A capture that parses but does not fit the model (another speaker, another marker placement, other
  // units): what looks wrong, with the figures (implausible_marker_track).
  std::vector<std::string> warnings;
};

// What makes a track from markers implausible, each with its figure: the capture's rigid markers more than
// 3 mm RMS from the model's rigid reference, a median residual over 3 mm (the model's own capture: about the
// marker noise; the sample 0.35 mm), or a coefficient beyond 15 σ of the model's capture (the sample's own
// capture reaches 6.3 σ).
std::vector<std::string> implausible_marker_track(const MarkerTrackResult& r, const SparseModel& model);

// Throws dh::Error when fewer than 3 of the model's rigid markers are in the capture, or no frame can be
// aligned. Markers of the capture that the model does not know are ignored. A model without rigid markers
// (built from a stabilised capture, sparse_modes.h) takes the capture as stabilised in its head frame too.
MarkerTrackResult track_from_markers(const MarkerSequence& markers, const SparseModel& model,
                                     const MarkerTrackOptions& options = {});

}  // namespace dh
