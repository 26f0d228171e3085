// Local polynomial smoothing of rigid poses over time, window by cross-validation: see pose_smoothing.h.
#include "sparse/pose_smoothing.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/parallel_for.h"

namespace dh {
namespace {

constexpr int kChunks = 16;

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + mid));
  return m;
}

// Equivalent kernel of a weighted local polynomial fit evaluated at the centre frame f:
//   l_s = w_s x_sᵀ M⁻¹ e₀,  M = Σ w_s x_s x_sᵀ,  x_s = [1, τ_s, τ_s², …],  τ_s = (frame_s − f) / W,
// over poses [lo, hi). Returns false when the window holds a single pose (keep it as it is).
class LocalKernel {
 public:
  LocalKernel(int half_window, int degree) : W_(half_window), degree_(degree) {
    // The common case, a complete window of equally weighted frames, computed once.
    std::vector<int> frames(2 * W_ + 1);
    std::vector<double> weight(2 * W_ + 1, 1.0);
    for (int s = 0; s <= 2 * W_; ++s) frames[s] = s;
    compute(frames, weight, W_, 0, 2 * W_ + 1, full_);
  }

  bool at(const std::vector<int>& frames, const std::vector<double>& weight, int k, int lo, int hi,
          std::vector<double>& l) const {
    const int count = hi - lo;
    if (count <= 1) return false;
    if (count == 2 * W_ + 1) {
      bool uniform = true;
      for (int s = lo; s < hi && uniform; ++s) uniform = weight[s] == weight[k];
      if (uniform) {
        l = full_;
        return true;
      }
    }
    return compute(frames, weight, k, lo, hi, l);
  }

 private:
  bool compute(const std::vector<int>& frames, const std::vector<double>& weight, int k, int lo, int hi,
               std::vector<double>& l) const {
    const int count = hi - lo;
    int degree = degree_;
    while (degree > 0 && count < 2 * degree + 1) --degree;
    const int K = degree + 1;
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(K, K);
    Eigen::VectorXd x(K);
    auto basis = [&](int s) {
      const double tau = static_cast<double>(frames[s] - frames[k]) / W_;
      double p = 1;
      for (int d = 0; d < K; ++d, p *= tau) x(d) = p;
    };
    for (int s = lo; s < hi; ++s) {
      basis(s);
      M.selfadjointView<Eigen::Lower>().rankUpdate(x, weight[s]);
    }
    const Eigen::VectorXd g = M.selfadjointView<Eigen::Lower>().ldlt().solve(Eigen::VectorXd::Unit(K, 0));
    if (!g.allFinite()) return false;
    l.resize(count);
    for (int s = lo; s < hi; ++s) {
      basis(s);
      l[s - lo] = weight[s] * x.dot(g);
    }
    return true;
  }

  int W_, degree_;
  std::vector<double> full_;
};

// Calls fn(k, lo, hi) for the poses of chunk `chunk`, [lo, hi) = the poses within ±W frames of pose k.
template <typename Fn>
void for_each_window(const std::vector<int>& frames, int W, int chunk, Fn&& fn) {
  const int n = static_cast<int>(frames.size());
  const auto [begin, end] = chunk_range(n, kChunks, chunk);
  if (begin >= end) return;
  int lo =
      static_cast<int>(std::lower_bound(frames.begin(), frames.end(), frames[begin] - W) - frames.begin());
  int hi = begin;
  for (int k = begin; k < end; ++k) {
    while (frames[lo] < frames[k] - W) ++lo;
    if (hi < k) hi = k;
    while (hi < n && frames[hi] <= frames[k] + W) ++hi;
    fn(k, lo, hi);
  }
}

}  // namespace

namespace {

// The half window chosen by leave-one-out cross-validation of the rotation fit (quaternions `quat`), over
// the candidates (into out.candidates, with their scores in out.cv_score).
int cross_validated_half_window(const std::vector<int>& frames, const std::vector<double>& weight,
                                const std::vector<Eigen::Vector4d>& quat, const PoseSmoothingOptions& options,
                                int threads, PoseSmoothingResult& out) {
  const int n = static_cast<int>(frames.size());
  // Candidates 4, 6, 8, 11, 16, 23, 32, 45, 64 (×√2 steps), up to max_half_window; CV on every
  // `stride`-th pose (plenty of frames for the choice, a fraction of the cost).
  for (double w = 4; std::lround(w) <= std::max(options.max_half_window, 1); w *= std::sqrt(2.0))
    out.candidates.push_back(static_cast<int>(std::lround(w)));
  if (out.candidates.empty()) out.candidates.push_back(std::max(options.max_half_window, 1));
  const int stride = std::max(1, n / 8000);
  for (int candidate : out.candidates) {
    const LocalKernel kernel(candidate, options.degree);
    std::vector<double> score(kChunks, 0.0);
    parallel_for(kChunks, threads, [&](int chunk) {
      std::vector<double> l;
      for_each_window(frames, candidate, chunk, [&](int k, int lo, int hi) {
        if (k % stride != 0 || !kernel.at(frames, weight, k, lo, hi, l)) return;
        const double self = l[k - lo];
        if (!(self < 1 - 1e-9)) return;
        Eigen::Vector4d fit = Eigen::Vector4d::Zero();
        for (int s = lo; s < hi; ++s) fit += l[s - lo] * quat[s];
        score[chunk] += weight[k] * (quat[k] - fit).squaredNorm() / ((1 - self) * (1 - self));
      });
    });
    double total = 0;
    for (double s : score) total += s;
    out.cv_score.push_back(total);
  }
  return out.candidates[std::min_element(out.cv_score.begin(), out.cv_score.end()) - out.cv_score.begin()];
}

}  // namespace

PoseSmoothingResult smooth_rigid_poses(const std::vector<int>& frames,
                                       const std::vector<Eigen::Matrix3d>& rotation,
                                       const std::vector<Eigen::Vector3d>& translation,
                                       const std::vector<double>& weight, const Eigen::Vector3d& centre,
                                       const PoseSmoothingOptions& options, int threads) {
  const int n = static_cast<int>(frames.size());
  if (rotation.size() != frames.size() || translation.size() != frames.size() ||
      weight.size() != frames.size())
    throw Error("pose smoothing: frames, rotations, translations and weights differ in length");
  if (options.degree < 0 || options.degree > 6)
    throw Error("pose smoothing: polynomial degree must be in [0, 6], got " + std::to_string(options.degree));
  threads = resolve_thread_count(threads);
  PoseSmoothingResult out;
  out.rotation = rotation;
  out.translation = translation;
  if (options.half_window == 0 || n < 2) return out;

  // Quaternions with consistent signs along the sequence (q and −q are the same rotation), and the
  // capture-space position of `centre`.
  std::vector<Eigen::Vector4d> quat(n);
  std::vector<Eigen::Vector3d> point(n);
  for (int k = 0; k < n; ++k) {
    Eigen::Quaterniond q(rotation[k]);
    q.normalize();
    quat[k] = q.coeffs();
    if (k > 0 && quat[k].dot(quat[k - 1]) < 0) quat[k] = -quat[k];
    point[k] = rotation[k].transpose() * (centre - translation[k]);
  }

  int W = options.half_window;
  if (W < 0) W = cross_validated_half_window(frames, weight, quat, options, threads, out);
  out.half_window = W;

  const LocalKernel kernel(W, options.degree);
  std::vector<double> change_deg(n, 0.0), change_mm(n, 0.0);
  parallel_for(kChunks, threads, [&](int chunk) {
    std::vector<double> l;
    for_each_window(frames, W, chunk, [&](int k, int lo, int hi) {
      if (!kernel.at(frames, weight, k, lo, hi, l)) return;
      Eigen::Vector4d q = Eigen::Vector4d::Zero();
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      for (int s = lo; s < hi; ++s) {
        q += l[s - lo] * quat[s];
        p += l[s - lo] * point[s];
      }
      if (!(q.norm() > 1e-6)) return;
      const Eigen::Matrix3d R = Eigen::Quaterniond(q / q.norm()).toRotationMatrix();
      out.rotation[k] = R;
      out.translation[k] = centre - R * p;
      change_deg[k] =
          Eigen::AngleAxisd(Eigen::Quaterniond(R * rotation[k].transpose()).normalized()).angle() * 180.0 /
          M_PI;
      change_mm[k] = (p - point[k]).norm();
    });
  });
  out.change_median_deg = median_of(change_deg);
  out.change_max_deg = *std::max_element(change_deg.begin(), change_deg.end());
  out.change_median_mm = median_of(change_mm);
  out.change_max_mm = *std::max_element(change_mm.begin(), change_mm.end());
  return out;
}

}  // namespace dh
