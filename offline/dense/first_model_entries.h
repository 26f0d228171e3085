// The build's second pass (issues 13 and 17): entries that the first densification's model finds where the
// transfer gave none, then eq. 3 again with them.
//
// From the model's own shape at each viseme's α, along the model's own vertex normals, the scan's crossing
// nearest to the predicted point within reach either way, moved onto the scan's tangent plane there (as the
// transfer's onto_hit_plane). Two sets of vertices look for their skin this way:
//
// 1. The lip band (NormalTransferOptions::lip_band_of_mouth_width: the reference vertices near the mouth
//    rim). It takes no ray of the affine transfer: cast along the sparse mesh's normals, which lean badly
//    over the lips, its
//    rays landed 1.9-2.8 mm from the true points at /m/ on the unseen-lips variant, and least squares carried
//    that into every shape. So the first densification fills the band between the rim and the skin beyond it
//    (densify.h), and that fill is close enough to look from. The band's mode prior becomes the fill's modes
//    (where the fill is the best guess the band had).
//    Measured against the fill alone (moving region, correspondence RMS; openings in % of /a/'s, model /
//    scan; the band's prior weight DensifyOptions::inner_lip_prior_weight = 20):
//      sample 1.083 → 1.066 mm, whole-sequence lip error 2.12 → 2.14 mm, /u/ 17 / 9 % as before;
//      unseen-lips variant 1.324 → 1.266 mm, /o/ 51 → 47 % (40 %), /O/ 82 → 79 % (73 %), /u/ 19 → 15 %
//      (8 %), /y/ 21 → 17 % (11 %), /2/ 36 → 32 % (25 %); /m/ closed as before, and with the lip-spanning
//      triangles kept 1 % open as before (neutral 13 → 7 %, scan 0 %).
//    On the sample 94 % of the band's entries are found (10 317 of 10 920); 23 of its 780 vertices are left
//    to the fill. With the prior towards the interpolated sparse modes instead of the fill's: 1.070 / 1.279
//    mm (prior weight 5). Reach 2 mm instead of 4: the variant 1.306 mm (its rounded lips lie further than 2
//    mm from the fill); 6 mm: as 4. A second round (the band's entries from the refitted model): 1.072 /
//    1.282 mm, no better.
// 2. The skin past the solved region (past_solved): the vertices outside the sparse coverage, which the first
//    densification carried by its extension (densify.h). The extension says where the skin went along it;
//    the scans say where it is across it. Their mode prior becomes the extension's modes. Measured on the
//    sample (moving region / the skin that moves less than 0.5 mm, 3379 vertices, correspondence RMS, along
//    the normal in brackets): without 0.894 (0.413) / 0.565 (0.320) mm; with, reach 2 mm: 0.880 (0.382) /
//    0.500 (0.188) mm; reach 4 mm: 0.880 / 0.510 mm. The skin that hardly moves is mostly outside the
//    coverage: without these entries it is the reference scan itself, noise and all (σ 0.3 mm per axis in
//    the sample), where with them eq. 3 averages over every scan. What is left there (0.46 mm) is the
//    reference's noise along the skin, which no scan's geometry can see.
// Looking again from the first model for the vertices the transfer did find: no change (1.084 / 1.327 mm on
// the sample / variant; the model already holds what its entries say there).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "dense/densify.h"
#include "dense/normal_transfer.h"

namespace dh {

struct FirstModelEntryOptions {
  double band_reach_mm = 4.0;  // how far from the first model's prediction the scan's crossing may lie: band
  double skin_reach_mm = 2.0;  // … and past the solved region
  bool past_solved = true;     // look for the skin past the solved region too (set 2 above)
  // The skin past the solved region's entries slid towards where the scan faces as the model does there
  // (normal_slide.h), the scan's normals averaged over `normal_smoothing_rings` rings (as the transfer's).
  // The model's normal is a fit's, so it is trusted less than the transfer's expected normal (24° against
  // 12°). The lip band's entries do not slide: there it cost the whole-sequence lip error (the mean
  // per-frame largest, test_dense_sample.cpp) 2.015 → 2.071 mm for 0.841 → 0.835 mm on the sample's moving
  // region. Measured (moving region, correspondence RMS; sample / unseen-lips variant / face × 1.2 / × 0.8;
  // the transfer's slide on): no slide here 0.843 / 0.919 / 1.063 / 0.696 mm; the skin's 0.841 / 0.914 /
  // 1.048 / 0.695; the band's too 0.835 / 0.900 / 1.043 / 0.697. With the densification's residual test off
  // (densify.h), the band's and the skin's at 12° / 24° / 36° / 60°: 0.838 / 0.895 / 1.028 / 0.711,
  // 0.829 / 0.895 / 1.030 / 0.691, 0.830 / 0.901 / 1.037 / 0.686, 0.832 / 0.907 / 1.043 / 0.686. (Every
  // slide step crossing the scan again; normal_slide.h gives today's figures.)
  NormalSlideOptions skin_slide{24.0};
  int normal_smoothing_rings = 3;
};

// One set's entries: its vertices, and the entries found of those sought (vertices × visemes, reference aside).
struct FirstModelEntryCount {
  int vertices = 0;
  long entries = 0, sought = 0;
};

struct FirstModelEntries {
  MatchedVisemes matched;       // the transfer's, with the entries found where it had none, in every viseme
                                // but the reference (which has its own vertices)
  Eigen::MatrixXd prior_modes;  // 3V × q: the given prior, with the two sets' rows the first model's modes
  FirstModelEntryCount band, past_solved;
};

// first: the first densification; beta: d × q; matched: the transfer's output it came from; visemes: the
// transfer's inputs (scans in the head frame); prior_modes: the first densification's mode prior
// (DensifyOptions::prior_modes). Visemes are processed over `threads` workers (0 = all cores; the result
// does not depend on it). Throws dh::Error when the visemes, β and matched visemes disagree in number.
FirstModelEntries first_model_entries(const DensifyResult& first, const Eigen::MatrixXd& beta,
                                      const MatchedVisemes& matched, const std::vector<TransferViseme>& visemes,
                                      int reference, const RowMatrixX3i& reference_triangles,
                                      const Eigen::MatrixXd& prior_modes, const FirstModelEntryOptions& options = {},
                                      int threads = 2);

}  // namespace dh
