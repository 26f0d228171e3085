// The whole sparse stage (paper §3): head-motion compensation, then PCA with missing data, giving the
// canonical SparseModel. This is what `densehead sparse` runs and what `densehead build` starts with.
//
//   markers ─ match --rigid-markers ─▶ estimate_head_motion (head_motion.h) ─▶ exclude frames that cannot
//   be aligned (fewer than 3 visible rigid markers) or show no face marker ─▶ drop markers never observed in
//   the aligned frames (warning) ─▶ apply_head_motion (the one copy of the data) ─▶ pca_with_missing
//   (pca_missing.h) ─▶ SparseModel (every field but `triangles`).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "common/marker_sequence.h"
#include "common/sparse_model.h"
#include "sparse/head_motion.h"
#include "sparse/pca_missing.h"

namespace dh {

struct SparseModesOptions {
  std::string rigid_pattern = "^HEAD";  // ECMAScript regex on labels: the markers that move with the skull
  int modes = 7;                        // q (ignored when variance > 0)
  double variance = 0;                  // > 0: smallest q reaching this share of the variance
  double tolerance = 1e-6;              // EM relative tolerance
  int max_iterations = 200;             // EM iteration cap
  int threads = 0;                      // 0 = all cores; results do not depend on it
  HeadAlignmentOptions head;               // reference building (threads taken from above)
  std::function<void(const std::string&)> progress;  // optional progress lines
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
