// PCA with missing data, as the paper does it (§3, after Roweis 1998 and Tipping & Bishop 1999):
//   1. R = markers observed in every frame. Classical PCA on them: mean X̄ʳ and q components uʳ (eq. 1).
//   2. α_t = projection of each frame's R part on uʳ.
//   3. For each marker outside R, its entries of the mean and of the q components by least squares over
//      the frames where it is seen (eq. 2 and the stacked system after it). (Done for every marker: for a
//      marker in R this reproduces X̄ʳ and uʳ exactly, so one M-step covers it.)
//   4. EM until convergence: α_t from all observed entries of frame t (E-step); then per marker its mean and
//      component entries by least squares over its observed frames (M-step). The objective
//          J = Σ_t Σ_{i seen in t} ‖X_i,t − X̄_i − Σ_k α_k,t u_k,i‖²
//      never increases; it is logged every iteration as the observed-entry RMS sqrt(J / #observations)
//      (mm, per observed 3D marker position). Stops when the relative decrease of J is below `tolerance`,
//      or after `max_iterations`, and says which.
//   5. Canonical form (canonical_modes.h): orthonormal modes sorted by variance, deterministic signs, σ_k,
//      explained-variance ratio.
//
// How it stays fast at paper scale (T = 39 000, N = 209): frames are grouped by their observed-mask
// pattern, and the E-step's q × q system is formed and inverted once per pattern, not per frame; each
// marker's M-step normal equations are sums of per-pattern α αᵀ sums; one streaming pass over the float
// data per iteration (data_pass.h) serves both steps; the reduced PCA of step 1 is computed by subspace
// iteration with the same pass, never forming the covariance matrix.
//
// Degenerate inputs: a marker never observed is an error here (sparse_modes.h drops it with a warning
// first); frames with nothing observed are ignored (warning); when R is too small for q components (fewer
// than q coordinates, or the R data vary in fewer than q directions) step 1 is replaced by PCA of the
// mean-imputed data (said in `initialisation_note`); q larger than the data allow is an error.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "common/marker_sequence.h"

namespace dh {

struct PcaMissingOptions {
  int modes = 7;                 // q (ignored when variance > 0)
  double variance = 0;           // in (0, 1]: choose q as the smallest whose share of the variance reaches it
  double tolerance = 1e-6;       // stop when (J_prev − J) / J_prev < tolerance
  int max_iterations = 200;      // EM iterations at most (>= 1)
  int threads = 0;               // 0 = std::thread::hardware_concurrency(); results do not depend on it
  std::vector<std::string> labels;  // optional marker names, for messages
  std::function<void(const std::string&)> progress;  // optional: one line per stage / iteration
};

enum class PcaInitialisation { ReducedPca, MeanImputedPca };
enum class PcaStopReason { Tolerance, MaxIterations, ZeroResidual };
const char* to_string(PcaInitialisation initialisation);  // "reduced-pca", "mean-imputed-pca"
const char* to_string(PcaStopReason reason);              // "tolerance", "max-iterations", "zero-residual"

struct PcaIteration {
  int iteration = 0;              // 1, 2, …
  double objective = 0;           // J (mm²) after this iteration's E-step
  double rms_mm = 0;              // sqrt(J / #observed marker positions)
  double relative_decrease = 0;   // (J_prev − J) / J_prev; 0 for the first iteration
};

struct PcaMissingTimings {
  double setup_s = 0;       // mask patterns, data statistics
  double init_s = 0;        // step 1-3 (reduced PCA, projection, least squares)
  double reduced_pca_s = 0; // of which step 1 (the reduced, or mean-imputed, PCA)
  double em_s = 0;          // step 4
  double canonical_s = 0;   // step 5
  int init_passes = 0;      // passes over the data in the subspace iteration of step 1
};

struct PcaMissingResult {
  Eigen::VectorXd mean;                // 3N, mm
  Eigen::MatrixXd modes;               // 3N × q, orthonormal, σ descending
  Eigen::VectorXd sigma;               // q, standard deviation of α_k over the frames (mm)
  Eigen::VectorXd explained_variance;  // q, σ_k² / total_variance (Σ < 1)
  Eigen::MatrixXd coefficients;        // T × q, canonical α per frame (0 for frames with nothing observed)
  double total_variance = 0;           // per frame (mm²): Σ σ_k² + residual variance of all N markers
  std::vector<int> always_observed;    // R (marker indices)
  Eigen::VectorXd observation_rate;    // N, fraction of the (non-empty) frames each marker is seen in
  PcaInitialisation initialisation = PcaInitialisation::ReducedPca;
  std::string initialisation_note;     // why the fallback was used, when it was
  Eigen::VectorXd initial_spectrum;    // leading eigenvalues of the step-1 PCA (mm², per frame)
  double initial_total_variance = 0;   // trace of that PCA's covariance (mm²): what `variance` is a share of
  std::vector<PcaIteration> log;       // one entry per EM iteration
  int iterations = 0;
  PcaStopReason stop_reason = PcaStopReason::MaxIterations;
  std::string stop_message;            // e.g. "relative decrease 4.1e-07 < tolerance 1e-06 at iteration 12"
  int patterns = 0;                    // distinct observed-mask patterns among the frames
  int empty_frames = 0;                // frames with nothing observed (ignored)
  std::vector<std::string> warnings;
  PcaMissingTimings timings;
};

// positions: T × 3N (mm, row t = x0 y0 z0 x1 …, exactly 0 where missing, as MarkerSequence stores them);
// observed: T × N (1 = seen).
// Throws dh::Error for a missing entry that is not 0, a marker never observed, fewer than 2 usable frames, q < 1, or q more than the
// data allow (more than min(frames − 1, 3N) or than the number of directions the data vary in).
PcaMissingResult pca_with_missing(const RowMatrixXf& positions, const RowMatrixXu8& observed,
                                  const PcaMissingOptions& options = {});

}  // namespace dh
