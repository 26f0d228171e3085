// The inner lip's entries from the model's first pass (issues 13 and 17).
//
// The lip band (NormalTransferOptions::lip_band_mm: the reference vertices near the mouth rim) takes no ray
// of the affine transfer: cast along the sparse mesh's normals, which lean badly over the lips, its rays
// landed 1.9-2.8 mm from the true points at /m/ on the unseen-lips variant, and least squares carried that
// into every shape. So the first densification fills the band between the rim and the skin beyond it
// (densify.h). That model is close enough to look for the band's skin from: in each viseme, from the
// model's own shape at the viseme's α, along the model's own vertex normals, the scan's crossing nearest to
// the predicted point within `reach_mm` either way, moved onto the scan's tangent plane there (as the
// transfer's onto_hit_plane). Those are the band's entries; the second densification solves the band by
// eq. 3 like the rest of the face, its mode prior towards the fill's modes (where the fill is the best
// guess the band had), and fills what still has too few entries as before.
//
// Measured against the fill alone (moving region, correspondence RMS; openings in % of /a/'s, model / scan;
// the band's prior weight DensifyOptions::inner_lip_prior_weight = 20):
//   sample 1.083 → 1.066 mm, whole-sequence lip error 2.12 → 2.14 mm, /u/ 17 / 9 % as before;
//   unseen-lips variant 1.324 → 1.266 mm, /o/ 51 → 47 % (40 %), /O/ 82 → 79 % (73 %), /u/ 19 → 15 % (8 %),
//   /y/ 21 → 17 % (11 %), /2/ 36 → 32 % (25 %); /m/ closed as before, and with the lip-spanning triangles
//   kept 1 % open as before (neutral 13 → 7 %, scan 0 %).
// On the sample 94 % of the band's entries are found (10 317 of 10 920); 23 of its 780 vertices are left to
// the fill. With the prior towards the interpolated sparse modes instead of the fill's: 1.070 / 1.279 mm
// (prior weight 5). Reach 2 mm instead of 4: the variant 1.306 mm (its rounded lips lie further than 2 mm
// from the fill); 6 mm: as 4. A second round (the band's entries from the refitted model): 1.072 /
// 1.282 mm, no better. Also looking again for every other vertex from the first model: no change (1.084 /
// 1.327 mm; the model already holds what its entries say there).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "dense/densify.h"
#include "dense/normal_transfer.h"

namespace dh {

struct LipBandRefitOptions {
  double reach_mm = 4.0;  // how far from the first model's prediction the scan's crossing may lie
};

struct LipBandRefitResult {
  MatchedVisemes matched;        // the transfer's, with the band's entries in every viseme but the reference
  Eigen::MatrixXd prior_modes;   // 3V × q: the given prior, with the band's rows the first model's modes
  int band_vertices = 0;         // band vertices the first model solved or filled (the candidates)
  long entries = 0, candidates = 0;  // band entries found, of band vertices × visemes (reference aside)
};

// first: the first densification (its band filled); beta: d × q; matched: the transfer's output it came
// from; visemes: the transfer's inputs (scans in the head frame); prior_modes: the first densification's
// mode prior (DensifyOptions::prior_modes). Visemes are processed over `threads` workers (0 = all cores;
// the result does not depend on it).
LipBandRefitResult lip_band_entries(const DensifyResult& first, const Eigen::MatrixXd& beta,
                                    const MatchedVisemes& matched, const std::vector<TransferViseme>& visemes,
                                    int reference, const RowMatrixX3i& reference_triangles,
                                    const Eigen::MatrixXd& prior_modes, const LipBandRefitOptions& options = {},
                                    int threads = 2);

}  // namespace dh
