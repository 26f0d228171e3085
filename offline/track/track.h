// Track: the coefficients that drive a dense model over time (x_t = mean + Σ_k α_tk Δ_k, dense_model.h).
// One type for every source (a capture's sparse fit, a phoneme timeline through the viseme table, markers
// replayed on a model) and every consumer (the batch renderer, glTF animation, the window player).
//
//   Track track = read_track_csv("t.csv");          // track_csv.h
//   Track at_30 = resample_track(track, 30.0);       // linear interpolation at t0 + i/30
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace dh {

using TrackMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Track {
  Eigen::VectorXd times;                // T, seconds, strictly increasing
  TrackMatrix coefficients;             // T × q: row t = α at times[t] (row-major: one frame is contiguous)
  std::vector<std::string> mode_names;  // q, e.g. "mode1"
  std::vector<std::string> phonemes;    // T (the phoneme sounding at each frame, "" for silence) or empty
  double rate_hz = 0;                   // frames per second when the times are uniform, else 0
  std::filesystem::path audio;          // the audio the track goes with, when known (else empty)

  int frame_count() const { return static_cast<int>(times.size()); }
  int mode_count() const { return static_cast<int>(coefficients.cols()); }
  bool has_phonemes() const { return !phonemes.empty(); }
};

// "mode1" … "modeq": the names a track gets when its source has none.
std::vector<std::string> default_mode_names(int q);

// frames/s when `times` (T ≥ 2) are uniform within 1e-6 of a step (the rate rounded to an integer when within
// 1e-6 of one), else 0. T < 2: 0.
double uniform_rate(const Eigen::VectorXd& times);

// Index of the last row whose time is ≤ t (0 when t is before the first row). T ≥ 1.
int frame_at_or_before(const Track& track, double t);

// α at time t (q): linear interpolation between the rows around t, the first/last row outside the track.
Eigen::VectorXf sample_track(const Track& track, double t);

// The track sampled at t0 + i/rate_hz for i = 0 … ⌊(t_last − t0)·rate_hz⌋ (t0 = the first row's time):
// coefficients linearly interpolated, phoneme of the row at or before each time. rate_hz > 0, T ≥ 1.
Track resample_track(const Track& track, double rate_hz);

// Checks the invariants above (sizes agree, times finite and increasing, coefficients finite); throws
// dh::Error naming `what` (e.g. a file name) and the first offending frame.
void check_track(const Track& track, const std::string& what);

}  // namespace dh
