// Learner against reference: how far apart two coefficient tracks put the face, at the same physical
// points (the model's vertices) and the same instants, per phoneme of the reference. What the player's
// compare panel lists (sorted: the sounds to practise first) and what colours its heat map.
//
// At time t the two shapes differ by D(t) = Σ_k (α_cmp,k(t) − α_ref,k(t)) Δ_k (paper eq. 3; the mean
// cancels), a 3V vector in mm; the frame's difference is max_v |D_v(t)|.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "track/track.h"

namespace dh {

struct PhonemeDifference {
  std::string phoneme;    // the reference's label ("" = silence)
  double start = 0, end = 0;  // s, track time from the reference's first frame
  double max_mm = 0;      // largest per-frame difference inside the interval
  double mean_mm = 0;     // mean of the per-frame differences inside it
  int worst_vertex = -1;  // where max_mm was reached
};

struct TrackComparison {
  std::vector<double> frame_max_mm;      // per reference frame: max over vertices of |D_v|
  std::vector<PhonemeDifference> by_phoneme;  // sorted by max_mm, largest first
};

// Largest per-vertex distance between the shapes of alpha and other (q each), mm; `worst` gets the vertex.
// modes: 3V × q (DenseModel::position_modes).
double max_vertex_difference(const Eigen::MatrixXf& modes, const std::vector<float>& alpha,
                             const std::vector<float>& other, int* worst = nullptr);

// The compared track is sampled at the reference's frame times (linear interpolation, track.h), both from
// their own first frame. Phoneme rows come from the reference's per-frame phonemes (phoneme_runs); none
// when it has none. Both tracks must have modes.cols() coefficients (dh::Error otherwise).
TrackComparison compare_tracks(const Eigen::MatrixXf& modes, const Track& reference, const Track& compared);

}  // namespace dh
