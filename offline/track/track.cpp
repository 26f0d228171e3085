#include "track/track.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace dh {

std::vector<std::string> default_mode_names(int q) {
  std::vector<std::string> names;
  for (int k = 0; k < q; ++k) names.push_back("mode" + std::to_string(k + 1));
  return names;
}

double uniform_rate(const Eigen::VectorXd& times) {
  const Eigen::Index T = times.size();
  if (T < 2) return 0;
  const double step = (times[T - 1] - times[0]) / static_cast<double>(T - 1);
  if (!(step > 0)) return 0;
  for (Eigen::Index t = 1; t < T; ++t)
    if (std::abs(times[t] - times[t - 1] - step) > 1e-6 * std::max(step, 1.0)) return 0;
  const double rate = 1.0 / step;
  return std::abs(rate - std::round(rate)) <= 1e-6 * rate ? std::round(rate) : rate;
}

int frame_at_or_before(const Track& track, double t) {
  const double* begin = track.times.data();
  const double* it = std::upper_bound(begin, begin + track.times.size(), t);
  return it == begin ? 0 : static_cast<int>(it - begin) - 1;
}

Eigen::VectorXf sample_track(const Track& track, double t) {
  const int j = frame_at_or_before(track, t);
  if (j + 1 >= track.frame_count() || t <= track.times[j]) return track.coefficients.row(j).transpose();
  const double w = (t - track.times[j]) / (track.times[j + 1] - track.times[j]);
  return ((1 - w) * track.coefficients.row(j).cast<double>() +
          w * track.coefficients.row(j + 1).cast<double>())
      .cast<float>()
      .transpose();
}

Track resample_track(const Track& track, double rate_hz) {
  const double t0 = track.times[0], t1 = track.times[track.frame_count() - 1];
  const int count = static_cast<int>(std::floor((t1 - t0) * rate_hz + 1e-9)) + 1;
  Track out;
  out.mode_names = track.mode_names;
  out.audio = track.audio;
  out.rate_hz = rate_hz;
  out.times.resize(count);
  out.coefficients.resize(count, track.mode_count());
  if (track.has_phonemes()) out.phonemes.resize(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const double t = t0 + i / rate_hz;
    out.times[i] = t;
    out.coefficients.row(i) = sample_track(track, t).transpose();
    if (track.has_phonemes())
      out.phonemes[static_cast<size_t>(i)] =
          track.phonemes[static_cast<size_t>(frame_at_or_before(track, t))];
  }
  return out;
}

void check_track(const Track& track, const std::string& what) {
  const int T = track.frame_count();
  if (T == 0) throw Error(what + ": the track has no frames");
  if (track.coefficients.rows() != T)
    throw Error(what + ": the track has " + std::to_string(T) + " times but " +
                std::to_string(track.coefficients.rows()) + " rows of coefficients");
  if (static_cast<int>(track.mode_names.size()) != track.mode_count())
    throw Error(what + ": the track has " + std::to_string(track.mode_count()) + " coefficient columns but " +
                std::to_string(track.mode_names.size()) + " mode names");
  if (track.has_phonemes() && static_cast<int>(track.phonemes.size()) != T)
    throw Error(what + ": the track has " + std::to_string(T) + " frames but " +
                std::to_string(track.phonemes.size()) + " phonemes");
  for (int t = 0; t < T; ++t) {
    if (!std::isfinite(track.times[t]) || (t > 0 && !(track.times[t] > track.times[t - 1])))
      throw Error(what + ": frame " + std::to_string(t) + ": times must be finite and increasing");
    if (!track.coefficients.row(t).allFinite())
      throw Error(what + ": frame " + std::to_string(t) + ": a coefficient is not finite");
  }
}

}  // namespace dh
