// Densification (paper §4.1, eq. 3): dense mean and dense modes from physically matched visemes.
//
//   X_i^dense ≈ X̄^dense + Σ_k β_{i,k} u_k^dense,   i = 1..d                               (eq. 3)
//
// with β_i = α_i, the viseme's sparse coefficients from its fit (eq. 4; the paper's "fair least-squares
// solution"). Per dense vertex the unknowns are its mean and its q mode vectors: a (q+1)-column least
// squares over the visemes where the transfer found the vertex (3 right-hand sides). A vertex seen in
// fewer than `min_visemes` visemes, or outside the sparse coverage, is not solved: the solved displacement
// (mean − reference, and the modes) is extended over it by the screened Laplace equation on the reference
// mesh (harmonic_extension.h), decaying to zero over `extension_length_mm` of surface distance, so a
// deformed face has no seam or tear and the skin just past the markers (the jaw line below the ear) still
// moves with the skin beside it.
//
// Robustness: a transfer that hits the wrong sheet of skin (a lip across the mouth opening, the other
// side of a fold) gives one viseme a point far from where the vertex really went; least squares then
// bends that vertex's modes towards it (a spike in a mode). Two tests drop such entries before the final
// solve (the second one unless `residual_test` is off), each keeping at least `min_visemes` per vertex:
//   1. neighbourhood: the entry's displacement from the reference, x_i(v) − ref(v), against the median
//      displacement of the vertex's mesh neighbours in the same viseme (motion is smooth over the skin);
//   2. model: the entry's deleted residual (the prediction error of the vertex's fit without that entry,
//      ‖r_i‖ / (1 − h_ii)) against the same threshold form; the worst entry goes first, then a refit.
// Thresholds: max(floor, factor × median of that quantity over all entries), mm.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "dense/normal_transfer.h"
#include "dense/unfold.h"

namespace dh {

struct DensifyOptions {
  int min_visemes = 0;             // 0 = q + 2 (one more than the unknowns, so a residual exists)
  // The decay length ℓ of the extension past the solved region (mm; 0 = none: the reference with zero
  // modes). Measured on the sample (moving region, correspondence RMS; the 263 moving vertices outside the
  // solved region), ℓ = 17 / 35 / 69 mm: 0.905 / 0.894 / 0.895 mm (0.97 / 0.83 / 0.85 mm); the 10 mm
  // smoothstep fall-off before: 1.066 mm (2.31 mm).
  double extension_length_mm = 35.0;
  int refinement_iterations = 0;   // alternate β (per viseme) and dense modes this many times (0 = β = α)
  double ridge = 1e-8;             // relative Tikhonov term on the modes (keeps a rank-poor vertex finite)
  bool reject_outliers = true;     // the tests above (only with prior_modes, see below)
  // Test 2 as well. Since the transfer refuses the crossings where the scan faces the wrong way
  // (NormalTransferOptions::normal_agreement_factor), the gross entries it was for are mostly gone, and
  // what it drops are mostly entries of the visemes least like the others (on the sample 53 at /f/, 41 at
  // /u/, 19 at /2/, none at /a/), whose deleted residuals are the largest because no other viseme predicts
  // them, as the rim's at /m/ were (test_rim_entries below). Without it the moving region is better but the
  // lips' worst vertex worse. Measured (moving region, correspondence RMS; sample / unseen-lips variant /
  // face × 1.2 / × 0.8; whole-sequence lip error, the mean per-frame largest), with / without it: 0.842 /
  // 0.914 / 1.053 / 0.695 mm, 1.994 mm against 0.835 / 0.908 / 1.036 / 0.688, 2.130 mm. Kept outside the
  // lip band only (every slide step crossing the scan again, normal_slide.h), the lip error was 2.079
  // against 2.015 mm. The lips come first, so it stays on.
  bool residual_test = true;
  // Per-viseme weights in the least squares (empty = 1): build_model gives (median ICP RMS / RMS_i)²,
  // capped at 1, so a viseme whose scan fit is poor (its registered points are off) counts less.
  std::vector<double> viseme_weights;
  // A vertex whose present visemes leave the (q+1)-parameter fit ill-determined (reciprocal condition
  // number of its normal matrix, β in units of one std per mode, below this) is not solved: its modes
  // would be noise amplified (spikes); the extension past the solved region carries it instead.
  double min_rcond = 0;
  // Prior on the dense modes: with d visemes whose α are correlated, the (q+1)-parameter fit of a vertex is
  // ill-determined in some directions of β (rcond ~1e-4 on the sample), and least squares alone fills them
  // with amplified noise (the spikes of the mode sheet). The prior pulls each vertex's mode vectors towards
  // `prior_modes` (3V × q: build_model gives the sparse modes interpolated at the vertex's facet
  // coordinates, i.e. "the skin moves like the markers around it") with the weight of `prior_weight`
  // visemes, measured in β units of one standard deviation per mode. The data decide every direction they
  // determine; the prior only the rest. Empty = no prior (ridge only).
  Eigen::MatrixXd prior_modes;
  double prior_weight = 5.0;
  // The prior's weight on the mouth rim (MatchedVisemes::on_rim): the sparse modes interpolated there are
  // the lip markers' motion extrapolated to where the lips end, which moves differently (measured on the
  // sample at /m/: rim error 1.17 mm RMS at weight 5, 1.06 at 1, 1.04 at 0.5, but no prior at all leaves
  // the rim's fit ill-determined: 7.7 mm). The rest of the face keeps prior_weight (its reason: the spikes),
  // and so does the outlier test everywhere (see reject_by_residual).
  double rim_prior_weight = 1.0;
  // The prior's weight on the inner lip (MatchedVisemes::inner_lip) where it has entries of its own (the
  // build's second pass, first_model_entries.h; its prior there is the first pass's fill). Its entries come from
  // a model's prediction, so they are held closer to it than the skin's. Measured on the sample, weight 5 /
  // 20 / 50: moving-region error 1.066 / 1.066 / 1.067 mm, whole-sequence lip error 2.18 / 2.14 / 2.12 mm
  // (2.12 before the second pass); unseen-lips variant 1.261 / 1.266 / 1.273 mm, /o/ open 45 / 47 / 48 %
  // (its scan 40 %), /u/ 14 / 15 / 16 % (8 %).
  double inner_lip_prior_weight = 20.0;
  bool diagnostics = true;  // mode_roughness_mm and ill_conditioned (the leave-one-out models skip them)
  // Whether the two tests judge the mouth rim's entries too. They do not by default. A rim entry is the
  // viseme's own boundary, snapped onto a segment that runs the rim's way (normal_transfer.h), so it cannot
  // be the wrong sheet of skin the tests look for. And the visemes with closed lips are the only ones where
  // the rim moves that far, so their entries have the largest deleted residuals of all and were the ones
  // dropped. Measured at /m/: 9 of 74 rim entries dropped on the sample, 12 on the unseen-lips variant, each
  // 0.3-0.8 mm from its true place; the model then put those vertices up to 3 mm off, mostly in front of
  // the closed lips. Rim error at /m/, judged / not judged: sample 0.79 / 0.65 mm, variant 1.06 / 1.01 mm.
  bool test_rim_entries = false;
  // The inner lip's fill (MatchedVisemes::inner_lip): the weight of its membrane term beside the thin plate.
  // Measured (lip band 10 mm), membrane alone / thin plate alone / both at weight 1: unseen-lips variant /m/
  // 0.5 / 0.1 / 0.2 % of the /a/ opening left; sample /u/ 30 / 25 / 29 % open (scan 9 %); sample
  // whole-sequence lip error 2.77 / 2.97 / 2.73 mm; sample moving-region RMS 1.588 / 1.579 / 1.580 mm.
  double inner_lip_membrane_weight = 1.0;
  // The modes smoothed where the visemes' α fold the skin, before the extension, and the mean where its
  // triangles turn their backs, after it (unfold.h; rounds 0 = off).
  UnfoldOptions unfold;
  double neighbour_factor = 5.0, neighbour_floor_mm = 1.5;  // test 1 threshold
  double residual_factor = 5.0, residual_floor_mm = 2.0;    // test 2 threshold
};

struct DensifyResult {
  Eigen::MatrixX3d mean;                 // V × 3, head frame, mm
  Eigen::MatrixXd modes;                 // 3V × q: rows 3v..3v+2 = vertex v, mm per unit of α_k
  std::vector<int> viseme_count;         // V: visemes where the vertex was present
  std::vector<std::uint8_t> solved;      // V: least squares solved (≥ min_visemes)
  Eigen::VectorXd weight;                // V: 1 solved; elsewhere the share of the solved displacement the
                                         // extension carries there, in [0, 1) (0 without one)
  Eigen::MatrixXd beta;                  // d × q: coefficients used (α, or refined)
  std::vector<double> residual_history;  // RMS fit residual over present entries (mm), per pass
  int solved_count = 0;
  int ill_conditioned = 0;               // solved vertices whose data alone have rcond < 1e-3 (prior needed)
  long restored_refused = 0;             // the transfer's refused crossings taken back (too few entries
                                         // without them: MatchedVisemes::refused) …
  std::vector<std::vector<std::uint8_t>> restored;  // … d × V: which
  int inner_lip_filled = 0;              // of the solved, inner-lip vertices filled between the rim and the
                                         // band beyond (MatchedVisemes::inner_lip), not solved by eq. 3
  std::vector<std::vector<std::uint8_t>> present;  // d × V: the entries used (the transfer's, less rejections)
  std::vector<int> rejected_neighbour;   // d: entries dropped by test 1, per viseme
  std::vector<int> rejected_residual;    // d: entries dropped by test 2, per viseme
  double neighbour_threshold_mm = 0, residual_threshold_mm = 0;
  UnfoldResult unfold;       // the modes' folds before and after (DensifyOptions::unfold)
  UnfoldResult unfold_mean;  // the mean's creases before and after (the same)
  // Per mode, the largest deviation of a solved vertex's mode vector from its neighbours' mean, at one
  // standard deviation of β_k over the visemes (mm): a spike measure (smooth modes give ~noise level).
  std::vector<double> mode_roughness_mm;
};

// matched: the transfer's output (d visemes over the reference's V vertices); alpha: d × q fitted sparse
// coefficients; reference: the reference scan in the head frame (positions V × 3, triangles).
DensifyResult densify(const MatchedVisemes& matched, const Eigen::MatrixXd& alpha, const RowMatrixX3f& reference,
                      const RowMatrixX3i& triangles, const DensifyOptions& options = {});

// Dense shape for coefficients α: mean + modes·α (V × 3).
Eigen::MatrixX3d dense_shape(const DensifyResult& model, const Eigen::VectorXd& alpha);

}  // namespace dh
