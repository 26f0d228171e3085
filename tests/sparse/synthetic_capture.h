// Synthetic marker captures with a known answer, for the sparse-stage tests and benchmark: a face of
// N markers whose deformation lies exactly in a known rank-q subspace, seen through a known head motion,
// with Gaussian noise and the paper's occlusion statistics (§3: 77 % of markers always seen, 17 % seen in
// 70-95 % of frames, 6 % seen in under 50 %), the missing entries correlated with a latent mouth
// coefficient (markers vanish when the "mouth" closes), not independent drops.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "common/marker_sequence.h"

namespace dh::test {

// Small deterministic generator (splitmix64), the same numbers on every platform.
struct Rng {
  std::uint64_t state;
  explicit Rng(std::uint64_t seed) : state(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) / 9007199254740992.0; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() {
    double u = uniform();
    while (u <= 0) u = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * uniform());
  }
};

struct SyntheticCaptureOptions {
  int frames = 2000;
  int markers = 209;  // total, rigid included
  int rigid = 6;      // labelled HEAD1…; they do not deform
  int modes = 7;
  std::vector<double> sigma = {40, 30, 24, 18, 14, 10, 8};  // std of α_k (mm; unit-norm modes over 3N)
  double noise_mm = 0.2;                                     // per coordinate
  bool head_motion = true;
  double rotation_deg = 12;     // amplitude of yaw / pitch / roll
  double translation_mm = 25;   // amplitude per axis
  double head_max_hz = 3.0;     // head motion: sinusoids of 0.1 Hz to this
  bool paper_missing = true;    // the 77 / 17 / 6 % pattern
  double flicker = 0.003;       // extra independent drops of the partly seen markers (more mask patterns)
  std::uint64_t seed = 1;
};

struct SyntheticCapture {
  MarkerSequence markers;        // capture coordinates: head motion + noise + missing (missing = 0)
  RowMatrixXf truth;             // T × 3N noise-free positions in the head frame, every marker, every frame
  Eigen::VectorXd mean;          // 3N, head frame
  Eigen::MatrixXd basis;         // 3N × q, orthonormal, zero on rigid markers
  Eigen::MatrixXd alpha;         // T × q, true coefficients (zero mean)
  std::vector<Eigen::Matrix3d> rotation;     // per frame: capture = rotation · head + translation
  std::vector<Eigen::Vector3d> translation;
  std::vector<int> rigid;        // marker indices of HEAD*
  std::vector<int> partly_seen;  // markers of the 17 % group
  std::vector<int> rarely_seen;  // markers of the 6 % group
};

// Rotation yaw (about y) · pitch (about x) · roll (about z), radians.
Eigen::Matrix3d euler_rotation(double yaw, double pitch, double roll);

// Smooth zero-mean unit-variance signal at 120 Hz: a few sinusoids of random frequency (0.1 Hz - max_hz).
Eigen::VectorXd smooth_signal(Rng& rng, int frames, double max_hz = 3.0);

SyntheticCapture make_synthetic_capture(const SyntheticCaptureOptions& o);

// Largest principal angle (degrees) between the column spaces of A and B (same row count).
double max_principal_angle_deg(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

}  // namespace dh::test
