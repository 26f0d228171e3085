// OcclusionModel: which markers the stereo system fails to reconstruct in which frames, like the paper's
// capture (§3): 77 % of the markers always seen, 17 % seen in 70–95 % of the frames, 6 % in under 50 %,
// mostly on the lips, which disappear when the lips are closed, pressed or rounded.
//
// Each marker gets a bucket (always / partly / mostly hidden) and a target observation rate in it. Its
// occlusion score per frame is a function of the mouth state (lip closure from jawOpen and mouthClose,
// mouthPress, rounding from mouthFunnel/Pucker, lip roll), or, for a few markers at the sides of the face,
// of head yaw (the view boundary), plus a little smooth per-marker noise; the marker is missing in the
// frames where its score is highest, as many as its target rate leaves. So occlusions are correlated with
// the mouth state, not independent drops, and the buckets hold on any sequence length.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/marker_sequence.h"
#include "synth/capture_track.h"
#include "synth/marker_layout.h"

namespace dh {

enum class VisibilityBucket : int { Always = 0, Partly = 1, Rarely = 2 };

struct OcclusionOptions {
  std::uint64_t seed = 1;
  double partly_fraction = 0.17, rarely_fraction = 0.06;  // of all markers; the rest always seen
  double partly_min_rate = 0.74, partly_max_rate = 0.93;  // observation rates drawn in [min, max]
  double rarely_min_rate = 0.15, rarely_max_rate = 0.45;
  double noise = 0.35;  // smooth per-marker noise added to the normalised score
};

struct OcclusionResult {
  RowMatrixXu8 observed;                  // T × N, 1 = seen
  std::vector<VisibilityBucket> buckets;  // N, as assigned
  Eigen::VectorXd target_rate;            // N
  Eigen::VectorXd mouth_closure;          // T: the mouth-state signal (closed + pressed + rounded), for tests
};

// The mouth-state signal per frame: high when the lips are closed, pressed or rounded.
Eigen::VectorXd mouth_state_signal(const CaptureTrack& track);

OcclusionResult simulate_occlusion(const MarkerLayout& layout, const CaptureTrack& track, const HeadMotion& head,
                                   const OcclusionOptions& options);

}  // namespace dh
