// Coefficient track from a phoneme timeline: each phoneme's viseme target (the model's α for that viseme)
// blended over time by Cohen & Massaro (1993) dominance functions, so that neighbouring sounds shape each
// other (rounded vowels round the consonants before them; bilabials still close the lips).
//
// Per segment s (start t_s, duration d_s, class parameters α_s, θ←_s, θ→_s, c_s, h_s; target T_s = α of
// its viseme), with centre t_c = t_s + d_s/2 and τ = t_c − t:
//   a = max(0, |τ| − h_s·d_s/2)                      (h = 0: Cohen–Massaro's peak at the centre; h = 1: flat
//                                                    over the segment, so a long /m/ stays closed throughout)
//   D_s(t) = α_s·exp(−θ←_s·a^c)  for τ ≥ 0 (anticipation),  α_s·exp(−θ→_s·a^c)  for τ < 0 (carry-over)
//   F(t) = Σ_s D_s(t)·T_s / Σ_s D_s(t)
// A segment is left out where its D is below 1e-9 of its own α (so F moves by at most ~1e-9 of a target
// distance when it leaves); the sum is formed relative to the largest D, so long segments do not underflow.
// Gaps in the timeline are silence; silences longer than `silence_piece` are cut into pieces of about that
// length, so that the face comes back to the neutral shape within a long pause.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "common/phoneme_timeline.h"
#include "track/track.h"
#include "track/viseme_table.h"

namespace dh {

struct CoarticulationOptions {
  double rate_hz = 120;         // frames per second of the track
  double silence_piece = 0.25;  // s
  double end_time = 0;          // s: the track runs to max(this, the last interval's end), silence after it
};

struct CoarticulationResult {
  Track track;  // frames t_0 + i/rate from min(0, first start) to the end; phoneme per frame ("" = silence)
  std::vector<std::pair<std::string, int>> unknown;  // symbols not in the table (given silence), with counts
};

// The target α (q) of each class of `table`, from the model's viseme table (label -> α). Throws dh::Error
// naming `model_name` and the table line when a class names a viseme the model does not have.
std::vector<Eigen::VectorXd> class_targets(
    const VisemeTable& table, const std::vector<std::pair<std::string, Eigen::VectorXd>>& visemes,
    const std::string& model_name);

// targets: one α (q) per class of `table` (class_targets); mode_names: q. rate_hz > 0.
CoarticulationResult coarticulate(const PhonemeTimeline& timeline, const VisemeTable& table,
                                  const std::vector<Eigen::VectorXd>& targets,
                                  const std::vector<std::string>& mode_names,
                                  const CoarticulationOptions& options = {});

}  // namespace dh
