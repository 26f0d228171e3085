#include "track_comparison.h"

#include <algorithm>

#include "common/error.h"
#include "play_session.h"

namespace dh {

double max_vertex_difference(const Eigen::MatrixXf& modes, const std::vector<float>& alpha,
                             const std::vector<float>& other, int* worst) {
  const Eigen::Index q = modes.cols();
  if (Eigen::Index(alpha.size()) != q || Eigen::Index(other.size()) != q)
    throw Error("difference of poses with " + std::to_string(alpha.size()) + " and " + std::to_string(other.size()) +
                " coefficients, the model has " + std::to_string(q) + " modes");
  Eigen::VectorXf delta(q);
  for (Eigen::Index k = 0; k < q; ++k) delta[k] = other[size_t(k)] - alpha[size_t(k)];
  const Eigen::VectorXf d = modes * delta;  // 3V, mm
  double largest = 0;
  int where = -1;
  for (Eigen::Index v = 0; 3 * v + 2 < d.size(); ++v) {
    const double n = d.segment<3>(3 * v).norm();
    if (n > largest || where < 0) {
      largest = n;
      where = int(v);
    }
  }
  if (worst) *worst = where;
  return largest;
}

TrackComparison compare_tracks(const Eigen::MatrixXf& modes, const Track& reference, const Track& compared) {
  if (reference.mode_count() != modes.cols() || compared.mode_count() != modes.cols())
    throw Error("compare: the tracks have " + std::to_string(reference.mode_count()) + " and " +
                std::to_string(compared.mode_count()) + " coefficient columns, the model " +
                std::to_string(modes.cols()) + " modes");
  if (reference.frame_count() == 0 || compared.frame_count() == 0) throw Error("compare: an empty track");
  TrackComparison out;
  std::vector<int> worst(size_t(reference.frame_count()), -1);
  const double t0 = reference.times[0];
  for (int i = 0; i < reference.frame_count(); ++i) {
    const auto row = reference.coefficients.row(i);
    const std::vector<float> a(row.data(), row.data() + row.size());
    const Eigen::VectorXf b = sample_track(compared, compared.times[0] + (reference.times[i] - t0));
    out.frame_max_mm.push_back(max_vertex_difference(modes, a, {b.data(), b.data() + b.size()}, &worst[size_t(i)]));
  }
  for (const PhonemeInterval& run : phoneme_runs(reference)) {
    PhonemeDifference row{run.label, run.start, run.end};
    int frames = 0;
    for (int i = 0; i < reference.frame_count(); ++i) {
      const double t = reference.times[i] - t0;
      const bool inside = t >= run.start && (t < run.end || (i + 1 == reference.frame_count() && t <= run.end));
      if (!inside) continue;
      const double d = out.frame_max_mm[size_t(i)];
      if (d > row.max_mm || row.worst_vertex < 0) {
        row.max_mm = d;
        row.worst_vertex = worst[size_t(i)];
      }
      row.mean_mm += d;
      ++frames;
    }
    if (frames == 0) continue;
    row.mean_mm /= frames;
    out.by_phoneme.push_back(row);
  }
  std::stable_sort(out.by_phoneme.begin(), out.by_phoneme.end(),
                   [](const PhonemeDifference& x, const PhonemeDifference& y) { return x.max_mm > y.max_mm; });
  return out;
}

}  // namespace dh
