#include "synth/occlusion_model.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "common/error.h"
#include "synth/random.h"

namespace dh {

namespace {

struct MouthChannels {
  Eigen::VectorXd closed, close, press_l, press_r, round, roll_lower, roll_upper;
};

double smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

MouthChannels mouth_channels(const CaptureTrack& track) {
  const int T = track.frame_count();
  auto column = [&](const char* name) -> Eigen::VectorXd {
    for (int k = 0; k < static_cast<int>(track.shapes.size()); ++k)
      if (track.shapes[k] == name) return track.weights.col(k).cast<double>();
    return Eigen::VectorXd::Zero(T);
  };
  MouthChannels m;
  const Eigen::VectorXd jaw = column("jawOpen"), lower = column("mouthLowerDown_L") + column("mouthLowerDown_R"),
                        upper = column("mouthUpperUp_L") + column("mouthUpperUp_R");
  m.close = column("mouthClose");
  m.closed.resize(T);
  for (int t = 0; t < T; ++t)  // lips apart when the jaw opens or the lips are pulled apart
    m.closed[t] = 1.0 - smoothstep(0.04, 0.3, jaw[t] + 0.25 * (lower[t] + upper[t]) - 1.5 * m.close[t]);
  m.press_l = column("mouthPress_L");
  m.press_r = column("mouthPress_R");
  m.round = column("mouthFunnel").cwiseMax(column("mouthPucker"));
  m.roll_lower = column("mouthRollLower");
  m.roll_upper = column("mouthRollUpper");
  return m;
}

// Unit-RMS smooth noise (a few sinusoids, 0.3–2.5 Hz).
Eigen::VectorXd smooth_noise(Rng& rng, int T, double rate_hz) {
  constexpr int kTerms = 3;
  double f[kTerms], phase[kTerms];
  for (int i = 0; i < kTerms; ++i) {
    f[i] = rng.uniform(0.3, 2.5);
    phase[i] = rng.uniform(0, 2 * std::numbers::pi);
  }
  Eigen::VectorXd n(T);
  for (int t = 0; t < T; ++t) {
    double s = 0;
    for (int i = 0; i < kTerms; ++i) s += std::sin(2 * std::numbers::pi * f[i] * t / rate_hz + phase[i]);
    n[t] = s * std::sqrt(2.0 / kTerms);
  }
  return n;
}

Eigen::VectorXd standardised(Eigen::VectorXd x) {
  const double mean = x.mean();
  x.array() -= mean;
  const double rms = std::sqrt(x.squaredNorm() / std::max<Eigen::Index>(1, x.size()));
  if (rms > 1e-12) x /= rms;
  return x;
}

}  // namespace

Eigen::VectorXd mouth_state_signal(const CaptureTrack& track) {
  const MouthChannels m = mouth_channels(track);
  return m.closed + 2.0 * (m.press_l + m.press_r) + 2.0 * m.round + m.roll_lower + m.roll_upper;
}

namespace {

// Which markers are rarely or partly seen, and their target observation rates (into out). Returns the face
// markers chosen at the sides (hidden by the head's yaw).
std::vector<int> assign_buckets(const MarkerLayout& layout, const OcclusionOptions& options, Rng& rng,
                                OcclusionResult& out) {
  const int N = layout.marker_count();
  // Rarely seen: mostly inner-lip markers (they vanish whenever the lips meet), a couple on
  // the lower outer lip. Partly seen: the remaining inner-lip markers, most outer-lip ones, a few face
  // markers next to the mouth (shadowed when the lips round or press) and at the sides (view boundary).
  std::vector<int> inner, outer, face_side, face_mouth;
  for (int i = 0; i < N; ++i) {
    const MarkerRegion r = layout.regions[i];
    if (r == MarkerRegion::LipUpperInner || r == MarkerRegion::LipLowerInner) inner.push_back(i);
    if (r == MarkerRegion::LipUpperOuter || r == MarkerRegion::LipLowerOuter) outer.push_back(i);
  }
  std::vector<int> face;
  for (int i = 0; i < N; ++i)
    if (layout.regions[i] == MarkerRegion::Face) face.push_back(i);
  auto shuffle = [&](std::vector<int>& v) {
    for (int i = static_cast<int>(v.size()) - 1; i > 0; --i) std::swap(v[i], v[rng.below(i + 1)]);
  };
  const int n_rarely = static_cast<int>(std::lround(options.rarely_fraction * N));
  const int n_partly = static_cast<int>(std::lround(options.partly_fraction * N));
  shuffle(inner);
  shuffle(outer);
  const int rarely_inner = std::min<int>(static_cast<int>(inner.size()), std::max(0, n_rarely - 2));
  std::vector<int> rarely(inner.begin(), inner.begin() + rarely_inner), partly;
  std::vector<int> outer_left = outer;
  for (int i = 0; i < n_rarely - rarely_inner && !outer_left.empty(); ++i) {
    // prefer the lower lip's middle: it rolls in and hides under the upper lip
    auto it = std::find_if(outer_left.begin(), outer_left.end(), [&](int m) {
      return layout.regions[m] == MarkerRegion::LipLowerOuter && std::abs(layout.neutral(m, 0)) < 12;
    });
    if (it == outer_left.end()) it = outer_left.begin();
    rarely.push_back(*it);
    outer_left.erase(it);
  }
  partly.assign(inner.begin() + rarely_inner, inner.end());
  // Face markers: the most lateral ones (view boundary with yaw) and those nearest the mouth corners.
  std::vector<int> by_side = face, by_mouth = face;
  std::sort(by_side.begin(), by_side.end(), [&](int a, int b) {
    return std::abs(layout.neutral(a, 0)) > std::abs(layout.neutral(b, 0));
  });
  const Eigen::Vector2d mouth_centre(0.0, layout.neutral.col(1)(layout.lip_markers()).mean());
  std::sort(by_mouth.begin(), by_mouth.end(), [&](int a, int b) {
    return (layout.neutral.row(a).head<2>().transpose().cast<double>() - mouth_centre).norm() <
           (layout.neutral.row(b).head<2>().transpose().cast<double>() - mouth_centre).norm();
  });
  const int n_face = std::max(0, (n_partly - static_cast<int>(partly.size())) / 3);
  const int n_side = n_face / 2;
  for (int i = 0; i < n_side && i < static_cast<int>(by_side.size()); ++i) face_side.push_back(by_side[i]);
  for (int m : by_mouth) {
    if (static_cast<int>(face_mouth.size()) >= n_face - n_side) break;
    if (std::find(face_side.begin(), face_side.end(), m) == face_side.end()) face_mouth.push_back(m);
  }
  const int n_outer = std::max(0, n_partly - static_cast<int>(partly.size()) - n_face);
  for (int i = 0; i < n_outer && i < static_cast<int>(outer_left.size()); ++i) partly.push_back(outer_left[i]);
  partly.insert(partly.end(), face_side.begin(), face_side.end());
  partly.insert(partly.end(), face_mouth.begin(), face_mouth.end());
  std::sort(rarely.begin(), rarely.end());
  std::sort(partly.begin(), partly.end());
  for (int i : rarely) {
    out.buckets[i] = VisibilityBucket::Rarely;
    out.target_rate[i] = rng.uniform(options.rarely_min_rate, options.rarely_max_rate);
  }
  for (int i : partly) {
    out.buckets[i] = VisibilityBucket::Partly;
    out.target_rate[i] = rng.uniform(options.partly_min_rate, options.partly_max_rate);
  }
  return face_side;
}

// Marker i hidden in the frames where its score is highest: exactly round((1 - rate) T) of them. The score
// per frame, from the mouth channels (and the head's yaw for the side markers), plus smooth noise.
void hide_by_score(const MarkerLayout& layout, const CaptureTrack& track, const HeadMotion& head,
                   const OcclusionOptions& options, const MouthChannels& m, bool at_side, int i, Rng& rng,
                   OcclusionResult& out) {
  const int T = track.frame_count();
  const float left = layout.left_sign;
  const MarkerRegion r = layout.regions[i];
  const double x = layout.neutral(i, 0);
  // Press on this marker's side: mouthPress_L acts on ICT's left.
  const double side = std::clamp(x * left / 25.0, -1.0, 1.0);
  const Eigen::VectorXd press = 0.5 * (1 + side) * m.press_l + 0.5 * (1 - side) * m.press_r;
  const bool lower = r == MarkerRegion::LipLowerInner || r == MarkerRegion::LipLowerOuter;
  const Eigen::VectorXd& roll = lower ? m.roll_lower : m.roll_upper;
  Eigen::VectorXd score;
  if (r == MarkerRegion::LipUpperInner || r == MarkerRegion::LipLowerInner)
    score = m.closed + 1.5 * m.close + 4.0 * press + 1.5 * m.round + 1.5 * roll;
  else if (is_lip(r))
    score = 0.6 * m.closed + 4.0 * press + 2.5 * m.round + 2.0 * roll;
  else if (at_side)
    // The side turning away from the cameras: yaw > 0 turns +x away (rotation about +y).
    score = (x > 0 ? 1.0 : -1.0) * head.yaw_rad;
  else
    score = 2.0 * m.round + 2.0 * (m.press_l + m.press_r) + 0.5 * m.closed;
  Eigen::VectorXd s = standardised(score) + options.noise * smooth_noise(rng, T, track.rate_hz);
  // Missing in the frames with the highest scores: exactly round((1 - rate) T) of them.
  const int hidden = static_cast<int>(std::lround((1.0 - out.target_rate[i]) * T));
  if (hidden <= 0) return;
  std::vector<int> order(T);
  std::iota(order.begin(), order.end(), 0);
  std::nth_element(order.begin(), order.begin() + (hidden - 1), order.end(),
                   [&](int a, int b) { return s[a] > s[b] || (s[a] == s[b] && a < b); });
  for (int k = 0; k < hidden; ++k) out.observed(order[k], i) = 0;
}

}  // namespace

OcclusionResult simulate_occlusion(const MarkerLayout& layout, const CaptureTrack& track,
                                   const HeadMotion& head, const OcclusionOptions& options) {
  const int N = layout.marker_count(), T = track.frame_count();
  OcclusionResult out;
  out.observed = RowMatrixXu8::Ones(T, N);
  out.buckets.assign(N, VisibilityBucket::Always);
  out.target_rate = Eigen::VectorXd::Ones(N);
  out.mouth_closure = mouth_state_signal(track);
  if (T == 0) return out;
  Rng rng(options.seed, "occlusion");

  const std::vector<int> face_side = assign_buckets(layout, options, rng, out);

  // --- Scores and thresholds.
  const MouthChannels m = mouth_channels(track);
  for (int i = 0; i < N; ++i) {
    if (out.buckets[i] == VisibilityBucket::Always) continue;
    const bool at_side = std::find(face_side.begin(), face_side.end(), i) != face_side.end();
    hide_by_score(layout, track, head, options, m, at_side, i, rng, out);
  }
  return out;
}

}  // namespace dh
