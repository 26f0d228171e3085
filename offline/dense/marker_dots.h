// The painted markers as a textured scan shows them (paper Fig. 1: the talker is painted with white dots,
// and the dense scans are textured): each white blob of the scan's colour map, mapped through the scan's
// UVs onto its surface. A dot is the marker's true physical point on that scan, where the fit of the
// sparse model (sparse_scan_fit.h) only knows the surface: its markers may slide along the skin, and a
// rounded vowel's lips fit as well with the jaw more open and the lips less rounded (issue 13).
//
// Steps: white texels (bright and unsaturated) → 4-connected blobs in texture space → every texel of a
// blob onto the scan triangle whose UV triangle holds it → the blob's 3-D centroid, area and normal →
// blobs split by a UV seam merged → dots the scan cannot have seen dropped (another surface right in
// front of them along their normal: the other lip of a closed mouth).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/mesh.h"

namespace dh {

struct MarkerDotOptions {
  int min_channel = 200;       // every channel of a paint texel at least this (0–255) …
  int max_spread = 45;         // … and max − min channel at most this (white, not skin or lips)
  double min_area_mm2 = 1.0;   // a blob smaller than this is noise (a 1.3 mm dot: 5.3 mm²) …
  double max_area_mm2 = 30.0;  // … larger is not a dot
  double min_mapped = 0.8;     // share of a blob's texels that must lie on the scan (else cut by its border)
  double merge_mm = 2.0;       // blobs closer than this are one dot split by a UV seam
  double hidden_mm = 4.0;      // a dot with the scan 1 mm to this far in front of it (along its normal) is hidden
                               // (the first mm is the scan's own noise: 0.3 mm on the sample)
};

struct MarkerDots {
  Eigen::MatrixX3d points;   // D × 3, scan units: each dot's centre on the surface
  Eigen::MatrixX3d normals;  // D × 3, unit, outward
  std::vector<double> area_mm2;  // D
  // Diagnostics: blobs found in the texture, and those dropped for each reason.
  int blobs = 0, wrong_size = 0, off_surface = 0, merged = 0, hidden = 0;
};

// The paint texels of `image` (RGB or RGBA; the options' colour test) as 4-connected blobs, each a list of
// texel indices (y · width + x).
std::vector<std::vector<int>> paint_blobs(const Image& image, const MarkerDotOptions& options = {});

// scan: positions, triangles, UVs (per vertex or per corner) and texture (RGB or RGBA). units_per_mm: the
// scan's units per mm (areas and distances above are in mm). Returns no dots when the scan has no texture or
// no UVs.
MarkerDots detect_marker_dots(const Mesh& scan, double units_per_mm = 1.0, const MarkerDotOptions& options = {});

}  // namespace dh
