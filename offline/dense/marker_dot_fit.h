// The sparse model's coefficients for one scan from the painted dots it shows (marker_dots.h), after the
// point-to-surface fit (sparse_scan_fit.h) has found the pose:
//
//   min over α of  Σ_{j matched} ‖x̄_j + U_j α − d_j‖²  +  λ Σ_k (α_k / σ_k)²        (mm², head frame)
//
// d_j the dot matched to marker j: the mutual nearest of the model's prediction x̄_j + U_j α within a
// radius, matched again after each solve (the prediction moves towards the dots, and more of them match).
// The surface fit knows only the distance to the scan, so its markers may slide along the skin: on the
// sample, a rounded vowel's lips fit as well with the jaw more open and the lips less rounded. The dots
// are the markers' true points; with them the scans' coefficients (β = α in eq. 4) and the sparse meshes
// the transfer starts from (Fig. 3: A′B′C′ are the matched dots) are those of the same physical points.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/sparse_model.h"

namespace dh {

struct MarkerDotFitOptions {
  double match_radius_mm = 3.0;        // a dot farther than this from its marker's prediction is not its dot
  int passes = 4;                      // match, solve; repeated
  double prior_weight = 0.01;          // λ (mm²), as the surface fit's
  double min_matched_fraction = 0.5;   // fewer matched markers: the dots are not used (the fit stays as it is)
  double warn_rms_mm = 2.0;            // build warns when the used dots lie farther than this from the fit
                                       // (sample, 7 modes: 0.45-0.94 mm RMS)
};

struct MarkerDotFitResult {
  bool used = false;            // enough dots matched: `alpha` and `sparse` are the dots'
  Eigen::VectorXd alpha;        // q; the surface fit's when !used
  Eigen::MatrixX3d sparse;      // N × 3, head frame: the model's shape at alpha, matched markers at their dots
  std::vector<int> dot;         // N: the dot matched to each marker, −1 none
  int matched = 0;              // markers with a dot
  int passes = 0;
  double rms_mm = 0;            // matched markers: prediction at alpha to their dots
  std::string stop_reason;      // "matches unchanged", "pass cap", "too few dots matched (…)"
};

// dots: D × 3, head frame (mm), e.g. a scan's dots through its fit's transform; alpha: the surface fit's.
MarkerDotFitResult fit_sparse_model_to_dots(const SparseModel& model, const Eigen::MatrixX3d& dots,
                                            const Eigen::VectorXd& alpha, const MarkerDotFitOptions& options = {});

}  // namespace dh
