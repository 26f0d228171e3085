// What a viewer sees through parted lips (issue 14): a mouth cavity stitched to the face's mouth rim, the
// upper teeth fixed to the head and the lower teeth riding on the jaw (jaw_motion.h). The paper names the
// missing teeth, tongue and inner lips as its limitation; these parts fill the opening with a plausible
// mouth, sized from the opening and kept behind the lips for every α within a Mahalanobis radius of the
// modes' σ.
//
// Mouth frame (mm): origin at the rim's centroid (mean shape), x to the viewer's right, y up, z towards the
// viewer. The dental arch is a parabola z = z0 − κ x² in it; each tooth a closed slab along the arch.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/dense_model.h"
#include "common/front_view.h"
#include "dense/jaw_motion.h"

namespace dh {

struct MouthInteriorOptions {
  // The teeth stay at least `clearance_mm` behind every lip vertex (the face within `lip_band_mm` of the
  // rim) for every α in the σ ellipsoid of radius `sigma_radius` (Σ (α_k/σ_k)² ≤ r²) that brings the
  // vertex level with a row: the depth of a lip vertex in front of the dental arch is convex in α and
  // only a 3-D image of α moves a vertex, so its lowest value is a small search per vertex (a bound per
  // coordinate instead put the teeth 6 mm further back than any α needs; sampled shapes let random α
  // through).
  // The clearance was 0.8 mm until the transfer's normal agreement test (normal_transfer.h) changed the
  // sample's lower lip: then one lip vertex reached inside a lower tooth at one of the 329 coefficient
  // vectors tests/head/test_teeth_clearance.cpp tries, so the search's bound is not exact (the jaw's motion is
  // linearised, and a vertex beside a tooth is not level with its front); 1.0 mm keeps every one out.
  double sigma_radius = 3;
  double clearance_mm = 1.0;
  double lip_band_mm = 15;
  // Sizes at a 50 mm wide mouth opening; everything scales with the opening's width.
  double arch_half_width_mm = 18;  // x of the canines
  double arch_depth_mm = 9;        // the canines this far behind the central incisors
  double upper_height_mm = 11, lower_height_mm = 9.5;
  double cavity_depth_mm = 45;
  double cavity_margin_mm = 3;  // the cavity stays this far behind the face wherever the face covers it
  int cavity_rings = 6;
};

struct MouthInterior {
  ModelPart cavity, upper_teeth, lower_teeth;
  // Diagnostics: the arches' front (z0, mouth frame, mm; negative = behind the rim's centroid), the
  // smallest gap between a lip vertex and the teeth over the σ ellipsoid (≥ clearance by construction), and
  // the scale (opening width / 50 mm).
  double upper_front_mm = 0, lower_front_mm = 0, scale = 1;
  double opening_width_mm = 0;
  int lip_vertices = 0;
  std::string message;
};

// `face`: the dense model's face (mean, modes, σ); `mouth_loop`: its mouth rim (face vertex indices, in the
// order its boundary edges run); `jaw`: the jaw's motion. Parts carry q modes like the face.
MouthInterior build_mouth_interior(const DenseModel& face, const std::vector<int>& mouth_loop, const JawMotion& jaw,
                                   const FrontViewFrame& frame, const MouthInteriorOptions& options = {});

}  // namespace dh
