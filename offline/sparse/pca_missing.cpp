// PCA with missing data (paper §3, eqs. 1-2; Roweis 1998 "EM algorithms for PCA and SPCA"). See
// pca_missing.h for the algorithm and the contract.
//
// Index: mask patterns (MaskPatterns) · per-pattern sums · data statistics · subspace iteration (step 1) ·
// E-step pattern systems · M-step · pca_with_missing.
//
// Notation: D = 3N coordinates, q modes, K = q + 1 (modes + the mean column). The model matrix is stored
// row-major as D × kp doubles (kp = K rounded up to a multiple of 4): row j = [u_1,j … u_q,j, X̄_j, 0…].
#include "sparse/pca_missing.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "common/dense_decompositions.h"
#include "common/error.h"
#include "common/format.h"
#include "common/parallel_for.h"
#include "common/timing.h"
#include "sparse/canonical_modes.h"
#include "sparse/data_pass.h"

namespace dh {

const char* to_string(PcaInitialisation initialisation) {
  return initialisation == PcaInitialisation::ReducedPca ? "reduced-pca" : "mean-imputed-pca";
}

const char* to_string(PcaStopReason reason) {
  switch (reason) {
    case PcaStopReason::Tolerance: return "tolerance";
    case PcaStopReason::MaxIterations: return "max-iterations";
    case PcaStopReason::ZeroResidual: return "zero-residual";
  }
  return "?";
}

namespace {

// Fixed number of chunks for every pass: the split, hence every sum, is the same whatever the thread count.
constexpr int kChunks = 8;

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

int round_up4(int k) { return (k + 3) / 4 * 4; }

// ---------------------------------------------------------------------------------------------------------
// Frames grouped by observed-mask pattern. Most frames of a capture share a few patterns; everything that
// depends only on which markers are seen (the E-step's q × q system, the M-step's exclusions) is computed
// per pattern.
struct MaskPatterns {
  int markers = 0;
  std::vector<int> of_frame;      // T: pattern id of each frame
  std::vector<int> first_frame;   // P: a frame showing the pattern (its mask row is the pattern)
  std::vector<int> frame_count;   // P
  std::vector<int> miss_begin;    // P + 1: CSR of the missing markers of each pattern
  std::vector<int> miss;
  std::vector<int> marker_begin;  // N + 1: CSR of the patterns in which each marker is missing
  std::vector<int> marker_miss;
  int empty = -1;                 // id of the pattern with nothing observed, or -1

  int count() const { return static_cast<int>(first_frame.size()); }
  int missing_count(int p) const { return miss_begin[p + 1] - miss_begin[p]; }
};

MaskPatterns group_mask_patterns(const RowMatrixXu8& observed) {
  const int T = static_cast<int>(observed.rows());
  const int N = static_cast<int>(observed.cols());
  MaskPatterns pat;
  pat.markers = N;
  pat.of_frame.resize(T);
  std::unordered_map<std::uint64_t, std::vector<int>> buckets;
  for (int t = 0; t < T; ++t) {
    const std::uint8_t* row = observed.row(t).data();
    std::uint64_t h = 1469598103934665603ull;
    int j = 0;
    for (; j + 8 <= N; j += 8) {
      std::uint64_t w;
      std::memcpy(&w, row + j, 8);
      h = (h ^ w) * 0x9E3779B97F4A7C15ull;
      h ^= h >> 29;
    }
    for (; j < N; ++j) h = (h ^ row[j]) * 1099511628211ull;
    auto& bucket = buckets[h];
    int id = -1;
    for (int candidate : bucket)
      if (std::memcmp(observed.row(pat.first_frame[candidate]).data(), row, N) == 0) {
        id = candidate;
        break;
      }
    if (id < 0) {
      id = pat.count();
      bucket.push_back(id);
      pat.first_frame.push_back(t);
      pat.frame_count.push_back(0);
    }
    pat.of_frame[t] = id;
    ++pat.frame_count[id];
  }
  const int P = pat.count();
  pat.miss_begin.assign(P + 1, 0);
  std::vector<int> per_marker(N, 0);
  for (int p = 0; p < P; ++p) {
    const std::uint8_t* row = observed.row(pat.first_frame[p]).data();
    int missing = 0;
    for (int i = 0; i < N; ++i)
      if (!row[i]) {
        pat.miss.push_back(i);
        ++per_marker[i];
        ++missing;
      }
    pat.miss_begin[p + 1] = pat.miss_begin[p] + missing;
    if (missing == N) pat.empty = p;
  }
  pat.marker_begin.assign(N + 1, 0);
  for (int i = 0; i < N; ++i) pat.marker_begin[i + 1] = pat.marker_begin[i] + per_marker[i];
  pat.marker_miss.resize(pat.marker_begin[N]);
  std::vector<int> fill(pat.marker_begin.begin(), pat.marker_begin.end() - 1);
  for (int p = 0; p < P; ++p)
    for (int k = pat.miss_begin[p]; k < pat.miss_begin[p + 1]; ++k) pat.marker_miss[fill[pat.miss[k]]++] = p;
  return pat;
}

// Per pattern p, the sum over its observed markers of per-marker vectors (N × width, row-major): from the
// total minus the missing ones, or directly when fewer markers are seen than missing (no cancellation for
// nearly empty patterns). Output P × width.
void sum_over_observed_markers(const MaskPatterns& pat, const std::vector<double>& per_marker, int width,
                               std::vector<double>& per_pattern) {
  const int N = pat.markers;
  const int P = pat.count();
  std::vector<double> total(width, 0.0);
  for (int i = 0; i < N; ++i)
    for (int k = 0; k < width; ++k) total[k] += per_marker[static_cast<size_t>(i) * width + k];
  per_pattern.assign(static_cast<size_t>(P) * width, 0.0);
  std::vector<char> missing(N, 0);
  for (int p = 0; p < P; ++p) {
    double* out = per_pattern.data() + static_cast<size_t>(p) * width;
    const int nm = pat.missing_count(p);
    if (nm <= N - nm) {
      std::copy(total.begin(), total.end(), out);
      for (int m = pat.miss_begin[p]; m < pat.miss_begin[p + 1]; ++m) {
        const double* v = per_marker.data() + static_cast<size_t>(pat.miss[m]) * width;
        for (int k = 0; k < width; ++k) out[k] -= v[k];
      }
    } else {
      for (int m = pat.miss_begin[p]; m < pat.miss_begin[p + 1]; ++m) missing[pat.miss[m]] = 1;
      for (int i = 0; i < N; ++i) {
        if (missing[i]) continue;
        const double* v = per_marker.data() + static_cast<size_t>(i) * width;
        for (int k = 0; k < width; ++k) out[k] += v[k];
      }
      for (int m = pat.miss_begin[p]; m < pat.miss_begin[p + 1]; ++m) missing[pat.miss[m]] = 0;
    }
  }
}

// Per marker i, the sum over the frames where it is seen of per-frame vectors, from per-pattern sums
// (P × width): total minus the patterns where it is missing, or directly when it is missing more often
// than seen. Output N × width.
void sum_over_observed_frames(const MaskPatterns& pat, const RowMatrixXu8& observed,
                              const std::vector<int>& seen_frames, const std::vector<double>& per_pattern,
                              int width, std::vector<double>& per_marker) {
  const int N = pat.markers;
  const int P = pat.count();
  std::vector<double> total(width, 0.0);
  for (int p = 0; p < P; ++p)
    for (int k = 0; k < width; ++k) total[k] += per_pattern[static_cast<size_t>(p) * width + k];
  const int T = static_cast<int>(pat.of_frame.size());
  per_marker.assign(static_cast<size_t>(N) * width, 0.0);
  for (int i = 0; i < N; ++i) {
    double* out = per_marker.data() + static_cast<size_t>(i) * width;
    if (2 * seen_frames[i] >= T) {
      std::copy(total.begin(), total.end(), out);
      for (int m = pat.marker_begin[i]; m < pat.marker_begin[i + 1]; ++m) {
        const double* v = per_pattern.data() + static_cast<size_t>(pat.marker_miss[m]) * width;
        for (int k = 0; k < width; ++k) out[k] -= v[k];
      }
    } else {
      for (int p = 0; p < P; ++p) {
        if (!observed(pat.first_frame[p], i)) continue;
        const double* v = per_pattern.data() + static_cast<size_t>(p) * width;
        for (int k = 0; k < width; ++k) out[k] += v[k];
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------------
// What the iterations need from the data, computed in one pass: per-coordinate sums over observed frames
// and each frame's squared norm.
struct DataStatistics {
  std::vector<double> sum;          // D: Σ_t y_j,t (missing entries are 0)
  std::vector<double> sum_squares;  // D
  std::vector<double> frame_norm2;  // T: ‖y_t‖²
  std::vector<int> seen_frames;     // N: frames in which marker i is seen
  std::vector<double> mean;         // D: observed mean of each coordinate
};

DataStatistics data_statistics(const RowMatrixXf& Y, const MaskPatterns& pat, int threads) {
  const int T = static_cast<int>(Y.rows());
  const int D = static_cast<int>(Y.cols());
  DataStatistics s;
  s.frame_norm2.resize(T);
  std::vector<std::vector<double>> sums(kChunks, std::vector<double>(2 * D, 0.0));
  parallel_for(kChunks, threads, [&](int chunk) {
    const auto [begin, end] = chunk_range(T, kChunks, chunk);
    double* s1 = sums[chunk].data();
    double* s2 = s1 + D;
    for (int t = begin; t < end; ++t) {
      const float* y = Y.row(t).data();
      double n2 = 0;
      for (int j = 0; j < D; ++j) {
        const double v = y[j];
        s1[j] += v;
        s2[j] += v * v;
        n2 += v * v;
      }
      s.frame_norm2[t] = n2;
      // The passes rely on missing entries being stored as 0 (they then drop out of every product).
      const int p = pat.of_frame[t];
      for (int m = pat.miss_begin[p]; m < pat.miss_begin[p + 1]; ++m) {
        const int i = pat.miss[m];
        if (y[3 * i] != 0 || y[3 * i + 1] != 0 || y[3 * i + 2] != 0)
          throw Error("PCA with missing data: frame " + std::to_string(t) + ", marker #" + std::to_string(i) +
                      " is marked missing but its position is not 0 (missing entries must be stored as 0)");
      }
    }
  });
  s.sum.assign(D, 0.0);
  s.sum_squares.assign(D, 0.0);
  for (int c = 0; c < kChunks; ++c)
    for (int j = 0; j < D; ++j) {
      s.sum[j] += sums[c][j];
      s.sum_squares[j] += sums[c][D + j];
    }
  const int N = pat.markers;
  s.seen_frames.assign(N, T);
  for (int i = 0; i < N; ++i)
    for (int m = pat.marker_begin[i]; m < pat.marker_begin[i + 1]; ++m)
      s.seen_frames[i] -= pat.frame_count[pat.marker_miss[m]];
  s.mean.assign(D, 0.0);
  for (int j = 0; j < D; ++j)
    if (s.seen_frames[j / 3] > 0) s.mean[j] = s.sum[j] / s.seen_frames[j / 3];
  return s;
}

// Runs one pass over all frames in kChunks chunks; per chunk its own B (D × kp), summed in chunk order.
// frame_for_chunk(chunk) returns the per-frame function of that chunk (so per-chunk accumulators stay
// private to a thread).
std::vector<double> run_pass(const RowMatrixXf& Y, const std::vector<double>& U, int kp, int threads,
                             const std::function<PassFrameFunction(int)>& frame_for_chunk) {
  const int T = static_cast<int>(Y.rows());
  const int D = static_cast<int>(Y.cols());
  std::vector<std::vector<double>> partial(kChunks);
  parallel_for(kChunks, threads, [&](int chunk) {
    const auto [begin, end] = chunk_range(T, kChunks, chunk);
    partial[chunk].assign(static_cast<size_t>(D) * kp, 0.0);
    const PassFrameFunction frame = frame_for_chunk(chunk);
    accumulate_pass(Y.data(), D, begin, end, U.data(), kp, partial[chunk].data(), frame);
  });
  std::vector<double> B = std::move(partial[0]);
  for (int c = 1; c < kChunks; ++c)
    for (size_t k = 0; k < B.size(); ++k) B[k] += partial[c][k];
  return B;
}

// ---------------------------------------------------------------------------------------------------------
// Step 1: leading eigenvectors of the covariance of the selected coordinates (R, or all of them with
// missing entries imputed by the mean) by subspace iteration with Rayleigh-Ritz, one data pass per
// iteration: (C U)_j = Σ_t (y_j,t − m_j)[seen] · w_t with w_t = U_Sᵀ (y_t − m)_S.
struct Spectrum {
  Eigen::VectorXd values;   // K, descending, per frame (mm²)
  Eigen::MatrixXd vectors;  // D × K, zero outside the selected coordinates
  int passes = 0;
  bool converged = false;
  // The last pass, kept so steps 2-3 need no pass of their own: w_t = U_sᵀ (y_t − m) for the basis U_s of
  // that pass (T × K), B = Σ_t y_t w_tᵀ (D × kp_pass), and the Ritz rotation V (K × K; vectors = U_s V).
  std::vector<double> w, B;
  int kp_pass = 0;
  Eigen::MatrixXd V;
};

// A deterministic start for the subspace iteration (xorshift), orthonormalised: rs × K.
Eigen::MatrixXd deterministic_start(int rs, int K) {
  Eigen::MatrixXd Us(rs, K);
  std::uint64_t state = 0x2545F4914F6CDD1Dull;
  for (int k = 0; k < K; ++k)
    for (int r = 0; r < rs; ++r) {
      state ^= state << 13;
      state ^= state >> 7;
      state ^= state << 17;
      Us(r, k) = static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
    }
  return thin_qr(Us).q;
}

// Σ_{t ∈ O_i} w_t per marker (N × K), from the per-frame w (T × K): the mean correction of (C U).
std::vector<double> sum_w_per_marker(const MaskPatterns& pat, const RowMatrixXu8& observed,
                                     const DataStatistics& stats, const std::vector<double>& w_frames,
                                     int K) {
  const int T = static_cast<int>(pat.of_frame.size());
  std::vector<double> w_pattern(static_cast<size_t>(pat.count()) * K, 0.0), w_marker;
  for (int t = 0; t < T; ++t) {
    double* dst = w_pattern.data() + static_cast<size_t>(pat.of_frame[t]) * K;
    const double* w = w_frames.data() + static_cast<size_t>(t) * K;
    for (int k = 0; k < K; ++k) dst[k] += w[k];
  }
  sum_over_observed_frames(pat, observed, stats.seen_frames, w_pattern, K, w_marker);
  return w_marker;
}

Spectrum leading_eigenvectors(const RowMatrixXf& Y, const RowMatrixXu8& observed, const MaskPatterns& pat,
                              const DataStatistics& stats, const std::vector<int>& selected_markers, int K,
                              int wanted, int frames_used, int threads) {
  const int T = static_cast<int>(Y.rows());
  const int D = static_cast<int>(Y.cols());
  const int N = pat.markers;
  const int rs = 3 * static_cast<int>(selected_markers.size());
  const int kp = round_up4(K);
  std::vector<int> rows;
  for (int i : selected_markers)
    for (int c = 0; c < 3; ++c) rows.push_back(3 * i + c);

  Eigen::MatrixXd Us = deterministic_start(rs, K);

  Spectrum out;
  Eigen::VectorXd previous;
  std::vector<double> U(static_cast<size_t>(D) * kp, 0.0);
  std::vector<double> w_frames(static_cast<size_t>(T) * K);
  std::vector<double> g_marker(static_cast<size_t>(N) * K), c_pattern;
  constexpr int kMaxPasses = 100;
  for (int pass = 1; pass <= kMaxPasses; ++pass) {
    std::fill(U.begin(), U.end(), 0.0);
    for (int r = 0; r < rs; ++r)
      for (int k = 0; k < K; ++k) U[static_cast<size_t>(rows[r]) * kp + k] = Us(r, k);
    // c_p = U_Sᵀ m_S per pattern.
    std::fill(g_marker.begin(), g_marker.end(), 0.0);
    for (int j : rows)
      for (int k = 0; k < K; ++k) g_marker[static_cast<size_t>(j / 3) * K + k] += U[static_cast<size_t>(j) * kp + k] * stats.mean[j];
    sum_over_observed_markers(pat, g_marker, K, c_pattern);
    const std::vector<double> B = run_pass(Y, U, kp, threads, [&](int) {
      return [&](int t, const double* z, double* a) {
        const double* c = c_pattern.data() + static_cast<size_t>(pat.of_frame[t]) * K;
        double* w = w_frames.data() + static_cast<size_t>(t) * K;
        for (int k = 0; k < K; ++k) a[k] = w[k] = z[k] - c[k];
        for (int k = K; k < kp; ++k) a[k] = 0;
      };
    });
    ++out.passes;
    const std::vector<double> w_marker = sum_w_per_marker(pat, observed, stats, w_frames, K);
    Eigen::MatrixXd X(rs, K);
    for (int r = 0; r < rs; ++r) {
      const int j = rows[r];
      for (int k = 0; k < K; ++k)
        X(r, k) = B[static_cast<size_t>(j) * kp + k] - stats.mean[j] * w_marker[static_cast<size_t>(j / 3) * K + k];
    }
    Eigen::MatrixXd H = Us.transpose() * X;
    H = 0.5 * (H + H.transpose());
    const SymmetricEigen eig = symmetric_eigen(H);
    const Eigen::VectorXd lambda = eig.values.reverse();
    const Eigen::MatrixXd V = eig.vectors.rowwise().reverse();
    bool converged = false;
    if (previous.size() == K) {
      double change = 0;
      for (int k = 0; k < std::min(wanted, K); ++k)
        change = std::max(change, std::abs(lambda(k) - previous(k)) / std::max(std::abs(lambda(k)), 1e-300));
      converged = change < 1e-10;
    }
    previous = lambda;
    if (converged || pass == kMaxPasses || rs == K) {
      // With K = all selected coordinates the first pass is already exact.
      out.converged = converged || rs == K;
      out.values = lambda / std::max(frames_used, 1);
      const Eigen::MatrixXd ritz = Us * V;
      out.vectors = Eigen::MatrixXd::Zero(D, K);
      for (int r = 0; r < rs; ++r) out.vectors.row(rows[r]) = ritz.row(r);
      out.w = std::move(w_frames);
      out.B = B;
      out.kp_pass = kp;
      out.V = V;
      break;
    }
    Us = thin_qr(X * V).q;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------------------
// E-step systems per pattern: G_p = U_Sᵀ U_S (+ a tiny ridge so a nearly empty pattern stays finite),
// its inverse, c_p = U_Sᵀ X̄_S and e_p = ‖X̄_S‖², all from per-marker terms.
struct PatternSystems {
  int q = 0;
  std::vector<double> inverse;  // P × q × q
  std::vector<double> c;        // P × q
  std::vector<double> e;        // P
};

PatternSystems pattern_systems(const MaskPatterns& pat, const std::vector<double>& U, int kp, int q) {
  const int N = pat.markers;
  const int width = q * q + q + 1;
  std::vector<double> per_marker(static_cast<size_t>(N) * width, 0.0);
  for (int i = 0; i < N; ++i) {
    double* out = per_marker.data() + static_cast<size_t>(i) * width;
    for (int c = 0; c < 3; ++c) {
      const double* u = U.data() + static_cast<size_t>(3 * i + c) * kp;
      for (int a = 0; a < q; ++a) {
        for (int b = 0; b < q; ++b) out[a * q + b] += u[a] * u[b];
        out[q * q + a] += u[a] * u[q];
      }
      out[q * q + q] += u[q] * u[q];
    }
  }
  std::vector<double> per_pattern;
  sum_over_observed_markers(pat, per_marker, width, per_pattern);
  double trace_all = 0;
  for (int i = 0; i < N; ++i)
    for (int a = 0; a < q; ++a) trace_all += per_marker[static_cast<size_t>(i) * width + a * q + a];
  const double ridge = 1e-12 * trace_all / q + 1e-300;

  const int P = pat.count();
  PatternSystems sys;
  sys.q = q;
  sys.inverse.assign(static_cast<size_t>(P) * q * q, 0.0);
  sys.c.assign(static_cast<size_t>(P) * q, 0.0);
  sys.e.assign(P, 0.0);
  Eigen::MatrixXd G(q, q);
  for (int p = 0; p < P; ++p) {
    const double* src = per_pattern.data() + static_cast<size_t>(p) * width;
    for (int a = 0; a < q; ++a) sys.c[static_cast<size_t>(p) * q + a] = src[q * q + a];
    sys.e[p] = src[q * q + q];
    if (p == pat.empty) continue;  // α = 0 for frames with nothing seen
    for (int a = 0; a < q; ++a)
      for (int b = 0; b < q; ++b) G(a, b) = src[a * q + b];
    G.diagonal().array() += ridge;
    const Eigen::MatrixXd inv = G.ldlt().solve(Eigen::MatrixXd::Identity(q, q));
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        sys.inverse.data() + static_cast<size_t>(p) * q * q, q, q) = 0.5 * (inv + inv.transpose());
  }
  return sys;
}

// One EM half-and-half pass: E-step with the current model U (α_t stored, J accumulated), and the data
// side of the M-step (B = Σ_t y_t a_tᵀ with a_t = [α_t, 1]).
struct EStepOutput {
  std::vector<double> B;  // D × kp
  double objective = 0;
};

EStepOutput e_step_pass(const RowMatrixXf& Y, const MaskPatterns& pat, const DataStatistics& stats,
                        const std::vector<double>& U, int kp, int q, std::vector<double>& alpha, int threads) {
  const PatternSystems sys = pattern_systems(pat, U, kp, q);
  std::vector<double> objective(kChunks, 0.0);
  EStepOutput out;
  out.B = run_pass(Y, U, kp, threads, [&](int chunk) {
    return [&, chunk](int t, const double* z, double* a) {
      const int p = pat.of_frame[t];
      double* al = alpha.data() + static_cast<size_t>(t) * q;
      const double* inv = sys.inverse.data() + static_cast<size_t>(p) * q * q;
      const double* c = sys.c.data() + static_cast<size_t>(p) * q;
      double b[64];
      double* bb = q <= 64 ? b : nullptr;
      std::vector<double> big;
      if (!bb) {
        big.resize(q);
        bb = big.data();
      }
      for (int k = 0; k < q; ++k) bb[k] = z[k] - c[k];
      double fit = 0;
      for (int k = 0; k < q; ++k) {
        double s = 0;
        for (int l = 0; l < q; ++l) s += inv[k * q + l] * bb[l];
        al[k] = s;
        a[k] = s;
        fit += bb[k] * s;
      }
      a[q] = 1.0;
      for (int k = q + 1; k < kp; ++k) a[k] = 0.0;
      // ‖y_S − X̄_S − U_S α‖² = ‖y_S − X̄_S‖² − bᵀα at the least-squares α.
      if (p != pat.empty) objective[chunk] += stats.frame_norm2[t] - 2.0 * z[q] + sys.e[p] - fit;
    };
  });
  for (double j : objective) out.objective += j;
  out.objective = std::max(out.objective, 0.0);
  return out;
}

// M-step: per marker i, least squares over its observed frames for its mode entries and mean
// (paper: "refine the u_k,i and X̄ by solving for each i the system X_i,t = X̄_i + Σ_k α_k,t u_k,i"),
// through the normal equations A_i [u_i; X̄_i] = B_i, A_i = Σ_{t ∈ O_i} a_t a_tᵀ.
void m_step(const MaskPatterns& pat, const RowMatrixXu8& observed, const DataStatistics& stats,
            const std::vector<double>& alpha, const std::vector<double>& B, int kp, int q,
            std::vector<double>& U) {
  const int K = q + 1;
  const int T = static_cast<int>(pat.of_frame.size());
  const int N = pat.markers;
  std::vector<double> s_pattern(static_cast<size_t>(pat.count()) * K * K, 0.0);
  std::vector<double> a(K);
  for (int t = 0; t < T; ++t) {
    if (pat.of_frame[t] == pat.empty) continue;
    const double* al = alpha.data() + static_cast<size_t>(t) * q;
    for (int k = 0; k < q; ++k) a[k] = al[k];
    a[q] = 1.0;
    double* s = s_pattern.data() + static_cast<size_t>(pat.of_frame[t]) * K * K;
    for (int r = 0; r < K; ++r)
      for (int c = r; c < K; ++c) s[r * K + c] += a[r] * a[c];
  }
  std::vector<double> s_marker;
  sum_over_observed_frames(pat, observed, stats.seen_frames, s_pattern, K * K, s_marker);
  Eigen::MatrixXd A(K, K);
  Eigen::MatrixXd rhs(K, 3);
  for (int i = 0; i < N; ++i) {
    const double* s = s_marker.data() + static_cast<size_t>(i) * K * K;
    for (int r = 0; r < K; ++r)
      for (int c = r; c < K; ++c) A(r, c) = A(c, r) = s[r * K + c];
    double trace = 0;
    for (int k = 0; k < q; ++k) trace += A(k, k);
    // Tiny ridge on the mode entries: a marker seen in fewer than q + 1 frames gets the smallest entries
    // that fit its observations instead of NaN.
    const double ridge = (stats.seen_frames[i] > q ? 1e-12 : 1e-8) * trace / q + 1e-300;
    for (int k = 0; k < q; ++k) A(k, k) += ridge;
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < K; ++k) rhs(k, c) = B[static_cast<size_t>(3 * i + c) * kp + k];
    const Eigen::MatrixXd x = A.ldlt().solve(rhs);
    for (int c = 0; c < 3; ++c) {
      double* u = U.data() + static_cast<size_t>(3 * i + c) * kp;
      for (int k = 0; k < K; ++k) u[k] = x(k, c);
    }
  }
}

std::string marker_name(const PcaMissingOptions& options, int i) {
  if (i < static_cast<int>(options.labels.size())) return options.labels[i];
  std::string name = "#";  // (not "#" + to_string: GCC 12 -Wrestrict false positive)
  name += std::to_string(i);
  return name;
}

// ---------------------------------------------------------------------------------------------------------
// pca_with_missing, in the steps of pca_missing.h.

// The number of leading entries of a descending spectrum above `relative` × the first: the directions the
// data vary in.
int numerical_rank(const Eigen::VectorXd& descending, double relative) {
  int rank = 0;
  while (rank < descending.size() && descending(rank) > relative * descending(0)) ++rank;
  return rank;
}

Error too_few_directions(int q, int rank, const std::string& detail) {
  return Error("cannot compute " + std::to_string(q) + " modes: the data vary in only " +
               std::to_string(rank) + " independent directions" + detail + "; ask for at most " +
               std::to_string(rank));
}

void check_arguments(const RowMatrixXf& Y, const RowMatrixXu8& observed, const PcaMissingOptions& options) {
  const int D = static_cast<int>(Y.cols());
  const int N = static_cast<int>(observed.cols());
  if (observed.rows() != Y.rows() || D != 3 * N)
    throw Error("PCA with missing data: positions are " + std::to_string(Y.rows()) + " × " +
                std::to_string(D) + " but the observed mask is " + std::to_string(observed.rows()) + " × " +
                std::to_string(N) + " (expected T × 3N and T × N)");
  if (options.max_iterations < 1)
    throw OptionError("max_iterations", "the EM iteration cap must be at least 1, got " +
                                            std::to_string(options.max_iterations));
  if (!(options.tolerance >= 0))
    throw OptionError("tolerance", format("the EM tolerance must be >= 0, got %g", options.tolerance));
  if (options.variance != 0 && !(options.variance > 0 && options.variance <= 1))
    throw OptionError("variance", format("the share of the variance to explain must be in (0, 1], got %g",
                                         options.variance));
}

// The data and what every step reads from it.
struct Problem {
  Problem(const RowMatrixXf& y, const RowMatrixXu8& mask, const PcaMissingOptions& opt)
      : Y(y), observed(mask), options(opt) {}

  const RowMatrixXf& Y;          // T × D
  const RowMatrixXu8& observed;  // T × N
  const PcaMissingOptions& options;
  int threads = 1;
  MaskPatterns pat;
  DataStatistics stats;
  int used_frames = 0;  // frames with something observed

  int frames() const { return static_cast<int>(Y.rows()); }
  int coordinates() const { return static_cast<int>(Y.cols()); }
  int markers() const { return static_cast<int>(observed.cols()); }
  void say(const std::string& line) const {
    if (options.progress) options.progress(line);
  }
};

// Mask patterns and data statistics; fills the result's pattern counts, R and the observation rates.
Problem prepare(const RowMatrixXf& Y, const RowMatrixXu8& observed, const PcaMissingOptions& options,
                PcaMissingResult& result) {
  Problem pr(Y, observed, options);
  pr.threads = resolve_thread_count(options.threads);
  pr.pat = group_mask_patterns(observed);
  const MaskPatterns& pat = pr.pat;
  result.patterns = pat.count() - (pat.empty >= 0 ? 1 : 0);
  result.empty_frames = pat.empty >= 0 ? pat.frame_count[pat.empty] : 0;
  pr.used_frames = pr.frames() - result.empty_frames;
  if (result.empty_frames > 0)
    result.warnings.push_back(std::to_string(result.empty_frames) +
                              " frames have no marker observed; they are ignored");
  pr.stats = data_statistics(Y, pat, pr.threads);
  const int N = pr.markers();
  for (int i = 0; i < N; ++i)
    if (pr.stats.seen_frames[i] == 0)
      throw Error("marker " + marker_name(options, i) + " is never observed: it has no data for the PCA");
  if (pr.used_frames < 2)
    throw Error("PCA with missing data needs at least 2 frames with observed markers, got " +
                std::to_string(pr.used_frames));
  result.observation_rate.resize(N);
  for (int i = 0; i < N; ++i) {
    result.observation_rate(i) = static_cast<double>(pr.stats.seen_frames[i]) / pr.used_frames;
    if (pr.stats.seen_frames[i] == pr.used_frames) result.always_observed.push_back(i);
  }
  return pr;
}

void check_mode_count(const Problem& pr, int q) {
  const int q_limit = std::min(pr.used_frames - 1, pr.coordinates());
  if (q < 1) throw OptionError("modes", "the number of modes must be at least 1, got " + std::to_string(q));
  if (q > q_limit)
    throw Error("cannot compute " + std::to_string(q) + " modes: " + std::to_string(pr.used_frames) +
                " usable frames and " + std::to_string(pr.markers()) + " markers allow at most " +
                std::to_string(q_limit));
}

// Total variance per frame of the coordinates of `markers` (the trace of their covariance, mm²).
double variance_of(const Problem& pr, const std::vector<int>& markers) {
  double total = 0;
  for (int i : markers)
    for (int c = 0; c < 3; ++c) {
      const int j = 3 * i + c;
      total += (pr.stats.sum_squares[j] - pr.stats.sum[j] * pr.stats.mean[j]) / pr.used_frames;
    }
  return total;
}

// Spectrum of the covariance of `markers`' coordinates with enough vectors for q modes; with a variance
// target (options.variance > 0) q is chosen: the smallest whose leading eigenvalues reach that share of
// `total`. `passes` counts the data passes.
Spectrum spectrum_for(const Problem& pr, const std::vector<int>& markers, double total, int& q, int& passes) {
  const double target = pr.options.variance;
  const int rs = 3 * static_cast<int>(markers.size());
  int wanted = target > 0 ? 8 : q;
  for (;;) {
    const int K = std::min(rs, round_up4(std::min(wanted, rs) + 5));
    Spectrum s = leading_eigenvectors(pr.Y, pr.observed, pr.pat, pr.stats, markers, K, std::min(wanted, K),
                                      pr.used_frames, pr.threads);
    passes += s.passes;
    if (target == 0) return s;
    double cumulative = 0;
    const int reliable = K == rs ? K : K - 5;
    for (int k = 0; k < reliable; ++k) {
      cumulative += s.values(k);
      if (cumulative >= target * total * (1 - 1e-12)) {
        q = k + 1;
        return s;
      }
    }
    if (K == rs) {
      q = rs;
      return s;
    }
    wanted = std::min(rs, 2 * wanted);
  }
}

// Step 1: classical PCA on R, the markers seen in every frame (eq. 1: X^r_t ≈ X̄^r + Σ_k α_k,t u^r_k), or
// PCA of the mean-imputed data when R cannot carry q components. Sets the result's initialisation fields
// and q; returns the spectrum.
Spectrum initial_pca(const Problem& pr, PcaMissingResult& result, int& q) {
  const PcaMissingOptions& options = pr.options;
  const std::vector<int>& R = result.always_observed;
  q = options.variance > 0 ? 0 : options.modes;
  Spectrum spectrum;
  std::string fallback;
  const int r = 3 * static_cast<int>(R.size());
  if (options.variance == 0 && r < q) {
    fallback = "only " + std::to_string(R.size()) + " markers (" + std::to_string(r) +
               " coordinates) are seen in every frame, fewer than the " + std::to_string(q) + " modes need";
  } else if (r == 0) {
    fallback = "no marker is seen in every frame";
  } else {
    const double total = variance_of(pr, R);
    pr.say("reduced PCA on the " + std::to_string(R.size()) + " always-seen markers");
    spectrum = spectrum_for(pr, R, total, q, result.timings.init_passes);
    result.initial_total_variance = total;
    if (options.variance > 0) check_mode_count(pr, q);
    const int rank = numerical_rank(spectrum.values, 1e-10);
    if (rank < q)
      fallback = "the " + std::to_string(R.size()) + " markers seen in every frame vary in only " +
                 std::to_string(rank) + " independent directions, fewer than the " + std::to_string(q) +
                 " modes need";
  }
  result.initialisation =
      fallback.empty() ? PcaInitialisation::ReducedPca : PcaInitialisation::MeanImputedPca;
  if (!fallback.empty()) {
    result.initialisation_note = fallback + "; initialising from PCA of the mean-imputed data instead";
    result.warnings.push_back(result.initialisation_note);
    pr.say(result.initialisation_note);
    std::vector<int> all(pr.markers());
    for (int i = 0; i < pr.markers(); ++i) all[i] = i;
    const double total = variance_of(pr, all);
    if (options.variance > 0) q = 0;
    spectrum = spectrum_for(pr, all, total, q, result.timings.init_passes);
    result.initial_total_variance = total;
    check_mode_count(pr, q);
    const int rank = numerical_rank(spectrum.values, 1e-10);
    if (rank < q) throw too_few_directions(q, rank, "");
  }
  if (!spectrum.converged)
    result.warnings.push_back("the step-1 PCA did not fully converge in its pass limit (close eigenvalues)");
  result.initial_spectrum =
      spectrum.values.head(std::min<Eigen::Index>(spectrum.values.size(), std::max(q, 1) + 5));
  double cumulative = 0;
  for (int k = 0; k < q; ++k) cumulative += spectrum.values(k);
  pr.say("step 1 (" + std::string(to_string(result.initialisation)) + "): q = " + std::to_string(q) +
         format(", %.1f %% of its variance, %d passes",
                100.0 * cumulative / std::max(result.initial_total_variance, 1e-300),
                result.timings.init_passes));
  return spectrum;
}

// The model matrix and the coefficients the EM works on.
struct Model {
  int q = 0;
  int kp = 0;                 // row stride of U: q + 1 rounded up to a multiple of 4
  std::vector<double> U;      // D × kp, row j = [u_1,j … u_q,j, X̄_j, 0…]
  std::vector<double> alpha;  // T × q
};

// [U | X̄] from step 1: its vectors on their coordinates (0 elsewhere), the mean on the same coordinates.
Model initial_model(const Problem& pr, const Spectrum& spectrum, int q, PcaInitialisation initialisation) {
  Model model;
  model.q = q;
  model.kp = round_up4(q + 1);
  const int D = pr.coordinates();
  model.U.assign(static_cast<size_t>(D) * model.kp, 0.0);
  for (int j = 0; j < D; ++j) {
    bool selected = initialisation == PcaInitialisation::MeanImputedPca;
    if (!selected) selected = pr.stats.seen_frames[j / 3] == pr.used_frames;
    if (!selected) continue;
    for (int k = 0; k < q; ++k) model.U[static_cast<size_t>(j) * model.kp + k] = spectrum.vectors(j, k);
    model.U[static_cast<size_t>(j) * model.kp + q] = pr.stats.mean[j];
  }
  model.alpha.assign(static_cast<size_t>(pr.frames()) * q, 0.0);
  return model;
}

// Steps 2-3: α by projection on the step-1 components (with U zero outside R the E-step is exactly that
// projection: G_p = I for every pattern), then for every marker its mean and mode entries by least squares
// over the frames it is seen in (eq. 2, X_i,t = X̄_i + Σ_k α_k,t u_k,i, stacked over t).
void initial_least_squares(const Problem& pr, const Spectrum& spectrum, PcaInitialisation initialisation,
                           Model& model) {
  const int q = model.q, kp = model.kp;
  if (initialisation == PcaInitialisation::ReducedPca && !spectrum.w.empty()) {
    // That projection is already in step 1's last pass: α_t = V_qᵀ w_t and Σ_t y_t [α_t, 1]ᵀ =
    // [B_pass V_q, Σ_t y_t] (one pass over the data saved).
    const int K = static_cast<int>(spectrum.V.rows());
    const int skp = spectrum.kp_pass;
    for (int t = 0; t < pr.frames(); ++t)
      for (int k = 0; k < q; ++k) {
        double a = 0;
        for (int l = 0; l < K; ++l) a += spectrum.V(l, k) * spectrum.w[static_cast<size_t>(t) * K + l];
        model.alpha[static_cast<size_t>(t) * q + k] = a;
      }
    const int D = pr.coordinates();
    std::vector<double> B(static_cast<size_t>(D) * kp, 0.0);
    for (int j = 0; j < D; ++j) {
      for (int k = 0; k < q; ++k) {
        double b = 0;
        for (int l = 0; l < K; ++l) b += spectrum.B[static_cast<size_t>(j) * skp + l] * spectrum.V(l, k);
        B[static_cast<size_t>(j) * kp + k] = b;
      }
      B[static_cast<size_t>(j) * kp + q] = pr.stats.sum[j];
    }
    m_step(pr.pat, pr.observed, pr.stats, model.alpha, B, kp, q, model.U);
  } else {
    const EStepOutput e = e_step_pass(pr.Y, pr.pat, pr.stats, model.U, kp, q, model.alpha, pr.threads);
    m_step(pr.pat, pr.observed, pr.stats, model.alpha, e.B, kp, q, model.U);
  }
}

// Whether EM stops after this iteration's E-step, and why (into the result).
bool em_stops(const PcaIteration& entry, double norm_all, const PcaMissingOptions& options,
              PcaMissingResult& result) {
  const int iteration = entry.iteration;
  if (entry.objective <= 1e-24 * norm_all) {
    result.stop_reason = PcaStopReason::ZeroResidual;
    result.stop_message = format("the model fits the observations exactly (objective %.3g) at iteration %d",
                                 entry.objective, iteration);
    return true;
  }
  if (iteration > 1 && entry.relative_decrease < options.tolerance) {
    result.stop_reason = PcaStopReason::Tolerance;
    result.stop_message = format("relative decrease %.3g < tolerance %.3g at iteration %d",
                                 entry.relative_decrease, options.tolerance, iteration);
    return true;
  }
  if (iteration >= options.max_iterations) {
    result.stop_reason = PcaStopReason::MaxIterations;
    result.stop_message =
        format("reached the iteration cap (%d) with relative decrease %.3g (tolerance %.3g)", iteration,
               entry.relative_decrease, options.tolerance);
    return true;
  }
  return false;
}

// Step 4: EM. E-step α_t from all observed entries of frame t, M-step each marker's mean and mode entries
// (eq. 2 per marker), until em_stops. The objective J is logged after every E-step.
void run_em(const Problem& pr, Model& model, double n_points, PcaMissingResult& result) {
  double norm_all = 0;
  for (double v : pr.stats.frame_norm2) norm_all += v;
  double previous = 0;
  for (int iteration = 1;; ++iteration) {
    const EStepOutput e =
        e_step_pass(pr.Y, pr.pat, pr.stats, model.U, model.kp, model.q, model.alpha, pr.threads);
    PcaIteration entry;
    entry.iteration = iteration;
    entry.objective = e.objective;
    entry.rms_mm = std::sqrt(e.objective / n_points);
    entry.relative_decrease = iteration > 1 ? (previous - e.objective) / previous : 0.0;
    result.log.push_back(entry);
    pr.say(format("EM iteration %3d: observed-entry RMS %.6f mm", iteration, entry.rms_mm) +
           (iteration > 1 ? format(", relative decrease %.3g", entry.relative_decrease) : ""));
    result.iterations = iteration;
    if (em_stops(entry, norm_all, pr.options, result)) break;
    previous = e.objective;
    m_step(pr.pat, pr.observed, pr.stats, model.alpha, e.B, model.kp, model.q, model.U);
  }
}

// Mean and covariance of α over the frames with something observed.
void coefficient_moments(const Problem& pr, const Eigen::Map<const RowMatrixXd>& A, Eigen::VectorXd& mean,
                         Eigen::MatrixXd& cov) {
  const int q = static_cast<int>(A.cols());
  mean = Eigen::VectorXd::Zero(q);
  for (int t = 0; t < pr.frames(); ++t)
    if (pr.pat.of_frame[t] != pr.pat.empty) mean += A.row(t).transpose();
  mean /= pr.used_frames;
  cov = Eigen::MatrixXd::Zero(q, q);
  for (int t = 0; t < pr.frames(); ++t)
    if (pr.pat.of_frame[t] != pr.pat.empty) {
      const Eigen::VectorXd d = A.row(t).transpose() - mean;
      cov.selfadjointView<Eigen::Lower>().rankUpdate(d);
    }
  cov = cov.selfadjointView<Eigen::Lower>();
  cov /= pr.used_frames;
}

// Step 5: canonical form (canonical_modes.h), σ and explained variances. α and U are consistent here
// (the last E-step used this U).
void canonical_form(const Problem& pr, const Model& model, double n_points, PcaMissingResult& result) {
  const int D = pr.coordinates(), T = pr.frames(), q = model.q, kp = model.kp;
  Eigen::VectorXd mean(D);
  Eigen::MatrixXd basis(D, q);
  for (int j = 0; j < D; ++j) {
    for (int k = 0; k < q; ++k) basis(j, k) = model.U[static_cast<size_t>(j) * kp + k];
    mean(j) = model.U[static_cast<size_t>(j) * kp + q];
  }
  const Eigen::Map<const RowMatrixXd> A(model.alpha.data(), T, q);
  Eigen::VectorXd alpha_mean;
  Eigen::MatrixXd alpha_cov;
  coefficient_moments(pr, A, alpha_mean, alpha_cov);
  const CanonicalModes canonical = canonicalize_modes(mean, basis, alpha_mean, alpha_cov);
  result.mean = canonical.mean;
  result.modes = canonical.modes;
  result.sigma = canonical.sigma;
  result.coefficients.resize(T, q);
  for (int t = 0; t < T; ++t) {
    if (pr.pat.of_frame[t] == pr.pat.empty)
      result.coefficients.row(t).setZero();
    else
      result.coefficients.row(t) = (canonical.transform * (A.row(t).transpose() - canonical.offset)).transpose();
  }
  // Total variance of the data under the fitted model: the modes' variance plus the residual variance,
  // the observed-entry residual per marker position extrapolated to all N markers. (The plain variance of
  // the observed entries would undercount markers that vanish in the extreme poses, and Σ explained could
  // exceed 1.) So Σ_k explained_k < 1, and 1 − Σ is the unexplained share.
  const double residual_per_frame = result.log.back().objective / n_points * pr.markers();
  result.total_variance = result.sigma.squaredNorm() + residual_per_frame;
  result.explained_variance = result.sigma.array().square() / std::max(result.total_variance, 1e-300);
  const int rank = numerical_rank(result.sigma, 1e-5);  // float storage: ~1e-6
  if (rank < q)
    throw too_few_directions(
        q, rank,
        " (mode " + std::to_string(rank + 1) +
            " has σ = " + format("%.3g mm against %.3g mm for mode 1)", result.sigma(rank), result.sigma(0)));
  if (!result.mean.allFinite() || !result.modes.allFinite() || !result.sigma.allFinite())
    throw Error("PCA with missing data produced non-finite values (degenerate data?)");
}

}  // namespace

PcaMissingResult pca_with_missing(const RowMatrixXf& Y, const RowMatrixXu8& observed,
                                  const PcaMissingOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  check_arguments(Y, observed, options);
  PcaMissingResult result;
  const Problem pr = prepare(Y, observed, options, result);
  result.timings.setup_s = seconds_since(start);
  if (options.variance == 0) check_mode_count(pr, options.modes);
  pr.say(std::to_string(pr.used_frames) + " frames, " + std::to_string(pr.markers()) + " markers, " +
         std::to_string(result.patterns) + " distinct observation patterns; R = " +
         std::to_string(result.always_observed.size()) + " markers seen in every frame");

  const auto init_start = std::chrono::steady_clock::now();
  int q = 0;
  const Spectrum spectrum = initial_pca(pr, result, q);  // step 1
  for (int i = 0; i < pr.markers(); ++i)
    if (pr.stats.seen_frames[i] <= q)
      result.warnings.push_back("marker " + marker_name(options, i) + " is seen in only " +
                                std::to_string(pr.stats.seen_frames[i]) + " frames, not more than the " +
                                std::to_string(q) + " modes: its mode entries are underdetermined");
  Model model = initial_model(pr, spectrum, q, result.initialisation);
  result.timings.reduced_pca_s = seconds_since(init_start);
  initial_least_squares(pr, spectrum, result.initialisation, model);  // steps 2-3
  result.timings.init_s = seconds_since(init_start);

  const auto em_start = std::chrono::steady_clock::now();
  double n_points = 0;  // observed marker positions
  for (int i = 0; i < pr.markers(); ++i) n_points += pr.stats.seen_frames[i];
  run_em(pr, model, n_points, result);  // step 4
  result.timings.em_s = seconds_since(em_start);
  pr.say("EM stopped: " + result.stop_message);

  const auto canonical_start = std::chrono::steady_clock::now();
  canonical_form(pr, model, n_points, result);  // step 5
  result.timings.canonical_s = seconds_since(canonical_start);
  return result;
}

}  // namespace dh
