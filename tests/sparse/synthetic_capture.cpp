// The synthetic captures of synthetic_capture.h, compiled once (a library) for every sparse test and the
// benchmark.
#include "sparse/synthetic_capture.h"

#include <Eigen/Geometry>
#include <algorithm>

#include "common/dense_decompositions.h"

namespace dh::test {

Eigen::Matrix3d euler_rotation(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Eigen::VectorXd smooth_signal(Rng& rng, int frames, double max_hz) {
  Eigen::VectorXd s = Eigen::VectorXd::Zero(frames);
  for (int c = 0; c < 6; ++c) {
    const double f = rng.uniform(0.1, max_hz), phase = rng.uniform(0, 2 * M_PI), a = rng.uniform(0.3, 1.0);
    for (int t = 0; t < frames; ++t) s(t) += a * std::sin(2 * M_PI * f * t / 120.0 + phase);
  }
  s.array() -= s.mean();
  const double sd = std::sqrt(s.squaredNorm() / frames);
  return sd > 0 ? Eigen::VectorXd(s / sd) : s;
}

SyntheticCapture make_synthetic_capture(const SyntheticCaptureOptions& o) {
  Rng rng(o.seed);
  const int T = o.frames, N = o.markers, q = o.modes, D = 3 * N;
  SyntheticCapture s;
  std::vector<std::string> labels(N);
  const int face = N - o.rigid;
  // (append, not "F" + to_string: GCC 12 -Wrestrict false positive)
  for (int i = 0; i < face; ++i) labels[i] = std::string("F").append(std::to_string(i + 1));
  for (int k = 0; k < o.rigid; ++k) {
    labels[face + k] = std::string("HEAD").append(std::to_string(k + 1));
    s.rigid.push_back(face + k);
  }
  // Face markers on a half-ellipsoid (x across, y up, z towards the camera), rigid markers on the skull.
  s.mean.resize(D);
  for (int i = 0; i < face; ++i) {
    const double u = rng.uniform(-1.1, 1.1), v = rng.uniform(-1.2, 0.9);
    s.mean.segment<3>(3 * i) << 70 * std::sin(u), 80 * v, 90 * std::cos(u) * std::cos(0.6 * v);
  }
  for (int k = 0; k < o.rigid; ++k) {
    const double a = 2 * M_PI * k / std::max(o.rigid, 1) + rng.uniform(-0.2, 0.2);
    s.mean.segment<3>(3 * (face + k)) << 75 * std::cos(a), 120 + rng.uniform(-15, 15), 60 * std::sin(a) - 20;
  }
  // Known subspace: random orthonormal modes on the face coordinates only.
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(D, q);
  for (int j = 0; j < 3 * face; ++j)
    for (int k = 0; k < q; ++k) g(j, k) = rng.normal();
  s.basis = thin_qr(g).q;
  s.alpha.resize(T, q);
  for (int k = 0; k < q; ++k) {
    const double sigma = k < static_cast<int>(o.sigma.size()) ? o.sigma[k] : o.sigma.back();
    s.alpha.col(k) = sigma * smooth_signal(rng, T);
  }
  s.truth.resize(T, D);
  for (int t = 0; t < T; ++t) s.truth.row(t) = (s.mean + s.basis * s.alpha.row(t).transpose()).cast<float>().transpose();

  // Head motion.
  const double hz = o.head_max_hz;
  const Eigen::VectorXd yaw = smooth_signal(rng, T, hz), pitch = smooth_signal(rng, T, hz), roll = smooth_signal(rng, T, hz);
  const Eigen::VectorXd tx = smooth_signal(rng, T, hz), ty = smooth_signal(rng, T, hz), tz = smooth_signal(rng, T, hz);
  const double deg = M_PI / 180.0;
  for (int t = 0; t < T; ++t) {
    if (o.head_motion) {
      s.rotation.push_back(euler_rotation(o.rotation_deg * deg * yaw(t) / 2, o.rotation_deg * deg * pitch(t) / 2,
                                          o.rotation_deg * deg * roll(t) / 2));
      s.translation.push_back(o.translation_mm / 2 * Eigen::Vector3d(tx(t), ty(t), tz(t)));
    } else {
      s.rotation.push_back(Eigen::Matrix3d::Identity());
      s.translation.push_back(Eigen::Vector3d::Zero());
    }
  }

  // Occlusion: the paper's buckets, missing when the mouth latent (α_1, mixed a little with α_2 per marker)
  // is below a per-marker quantile, plus rare independent flicker for the partly seen group.
  s.markers = MarkerSequence::with_size(T, labels, 120.0);
  s.markers.observed.setOnes();
  if (o.paper_missing) {
    const int partly = static_cast<int>(std::lround(0.17 * N)), rarely = static_cast<int>(std::lround(0.06 * N));
    std::vector<int> order(face);
    for (int i = 0; i < face; ++i) order[i] = i;
    for (int i = face - 1; i > 0; --i) std::swap(order[i], order[rng.next() % (i + 1)]);
    for (int k = 0; k < partly + rarely && k < face; ++k) (k < partly ? s.partly_seen : s.rarely_seen).push_back(order[k]);
    auto occlude = [&](int i, double rate, double flicker) {
      const double mix = rng.uniform(-0.4, 0.4);
      Eigen::VectorXd latent = s.alpha.col(0) + mix * s.alpha.col(1) * (o.sigma[0] / o.sigma[1]);
      std::vector<double> sorted(latent.data(), latent.data() + T);
      std::sort(sorted.begin(), sorted.end());
      const double threshold = sorted[std::min(T - 1, static_cast<int>((1.0 - rate) * T))];
      for (int t = 0; t < T; ++t)
        if (latent(t) < threshold || rng.uniform() < flicker) s.markers.observed(t, i) = 0;
    };
    for (int i : s.partly_seen) occlude(i, rng.uniform(0.72, 0.94), o.flicker);
    for (int i : s.rarely_seen) occlude(i, rng.uniform(0.25, 0.48), 0.0);
  }
  for (int t = 0; t < T; ++t) {
    for (int i = 0; i < N; ++i) {
      if (!s.markers.observed(t, i)) continue;
      const Eigen::Vector3d head = s.truth.block<1, 3>(t, 3 * i).transpose().cast<double>();
      const Eigen::Vector3d noise(rng.normal(), rng.normal(), rng.normal());
      const Eigen::Vector3d p = s.rotation[t] * head + s.translation[t] + o.noise_mm * noise;
      s.markers.positions.block<1, 3>(t, 3 * i) = p.cast<float>().transpose();
    }
  }
  return s;
}

double max_principal_angle_deg(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const Eigen::VectorXd s = singular_values(thin_qr(A).q.transpose() * thin_qr(B).q);
  return std::acos(std::clamp(s.minCoeff(), -1.0, 1.0)) * 180.0 / M_PI;
}

}  // namespace dh::test
