// The whole sparse stage (paper §3): head-motion compensation, then PCA with missing data, giving the
// canonical SparseModel. This is what `densehead sparse` runs and what `densehead build` starts with.
//
//   markers ─ match rigid_pattern ─▶ estimate_head_motion (head_motion.h; for a stabilised capture,
//   compensate_head_motion = false, identity_head_motion instead) ─▶ exclude frames that cannot
//   be aligned (fewer than 3 visible rigid markers) or show no face marker ─▶ drop markers never observed in
//   the aligned frames (warning) ─▶ apply_head_motion (the one copy of the data) ─▶ pca_with_missing
//   (pca_missing.h) ─▶ SparseModel (every field but `triangles`).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/marker_sequence.h"
#include "common/sparse_model.h"
#include "sparse/head_motion.h"
#include "sparse/model_head_motion.h"
#include "sparse/pca_missing.h"

namespace dh {

// The PCA's options (q or the variance share, EM tolerance and cap, threads, progress) are the base, not a
// copy; `labels` is set from the markers here. `threads` serves the head alignment too.
struct SparseModesResult;

struct SparseModesOptions : PcaMissingOptions {
  std::string rigid_pattern = "^HEAD";  // ECMAScript regex on labels: the markers that move with the skull
  // false: the capture is already in the head frame (stabilised); no poses are fitted, every marker is a
  // face marker and the model has no rigid markers (rigid_pattern is not used).
  bool compensate_head_motion = true;
  HeadAlignmentOptions head;            // reference building (threads taken from above)
  // After the first model: the head poses re-estimated from every marker with the modes as the face's
  // deformation (model_head_motion.h), then the PCA again; this many times (0 = the rigid fits only).
  int model_pose_passes = 0;
  ModelHeadMotionOptions model_pose;
  // A sparse stage already run (`densehead build --sparse`: read back from sparse.json,
  // sparse_model_file.h): compute_sparse_modes returns it as it is and does not look at the markers.
  std::shared_ptr<const SparseModesResult> reuse;
};

struct SparseModesTimings {
  double head_s = 0;   // estimate_head_motion
  double align_s = 0;  // apply_head_motion (+ marker/frame bookkeeping)
  double pca_s = 0;    // pca_with_missing (see pca.timings for its stages)
  double total_s = 0;
};

struct SparseModesResult {
  SparseModel model;                   // markers = the kept ones (never-observed markers dropped)
  HeadAlignmentResult head;               // per aligned frame transforms and residuals; excluded frames
  PcaMissingResult pca;                // EM log, stop reason, coefficients per PCA frame, timings
  int input_frames = 0;
  std::vector<int> pca_frames;         // input frame index of each PCA frame (row of pca.coefficients)
  std::vector<int> excluded_frames;    // input frames not used: not alignable, or no face marker seen
  int frames_without_markers = 0;      // of those: nothing observed at all
  int frames_only_rigid = 0;           // of those: only rigid markers observed
  std::vector<int> kept_markers;       // input index of each model marker
  std::vector<std::string> dropped_markers;  // labels of markers never observed (in the used frames)
  std::vector<std::string> warnings;   // everything worth telling the user, in order
  SparseModesTimings timings;
};

// Throws dh::Error (message says what and why) for: a bad regex, fewer than 3 usable rigid markers,
// no frame that can be aligned, q not possible for the data, or every marker dropped.
SparseModesResult compute_sparse_modes(const MarkerSequence& markers, const SparseModesOptions& options = {});

}  // namespace dh
