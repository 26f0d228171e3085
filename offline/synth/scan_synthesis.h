// ScanSynthesis: a static "3D scan" of the sample face holding one sustained sound (paper §2: 15 scans of
// vowels, fricatives and lip closure), made so that a pipeline cannot cheat: re-tessellated (its
// vertices correspond neither to the ICT face's nor to another scan's), in its own scanner coordinates, with
// noise and a few small holes, and a texture.
//
// Re-tessellation: (1) a random subset of the ICT triangles is split 1 -> 3 at a random interior point;
// (2) every vertex is then moved tangentially to a random point of its one-ring (part of the way towards a
// random point of one incident triangle), which keeps it on the surface; moves that would fold a
// triangle are shortened. Every scan vertex thus has an exact surface location (ICT triangle +
// barycentrics), and its position is that location evaluated on the deformed ICT face (head frame),
// plus Gaussian noise, then mapped by the scan's rigid transform:  scan = R · head + t.
// Holes: triangles within a few small disks (not on the lips) are removed. Optionally the lips are welded
// where they touch (weld_lips_mm). Vertex order is shuffled.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "synth/face_basis.h"
#include "synth/marker_layout.h"

namespace dh {

// The 15 sustained sounds: label (file stem) and a short description.
struct VisemeSpec {
  std::string label;
  std::string description;
  std::vector<std::pair<std::string, float>> shape_weights;  // ICT shape -> weight
};
const std::vector<VisemeSpec>& sample_visemes();
std::vector<float> viseme_weights(const VisemeSpec& spec, const FaceBasis& face);  // S

struct ScanOptions {
  std::uint64_t seed = 1;
  int min_splits = 1000, max_splits = 5500;  // triangles split 1 -> 3: ~10.4 k – 14.9 k vertices
  double relocate_min = 0.2, relocate_max = 0.45;  // fraction of the way to the one-ring point
  int min_holes = 3, max_holes = 5;
  double hole_min_radius_mm = 2.5, hole_max_radius_mm = 5.0;
  double hole_lip_clearance_mm = 12.0;  // no hole closer than this to a lip marker
  double noise_mm = 0.3;                // Gaussian, σ per axis
  double max_translation_mm = 500.0;    // scanner origin anywhere within this radius
  double units_per_mm = 1.0;            // the scanner's length unit: 0.001 = metres (scan = s · (R · head + t))
  // Touching lips welded into one surface: where the upper and the lower edge of the mouth opening come
  // within this distance of each other (mm, on the deformed face), the gap is closed by a strip of
  // triangles. 0 = never (the lips stay two sheets, as in the ICT mesh). On the ICT face the opening's edge
  // lies behind the lips' contact (8-9 mm apart at /m/ and at rest, measured), so what this welds is where
  // the edges do meet: the corners, and at 1.5 mm a little of /m/.
  double weld_lips_mm = 0.0;
};

struct SynthScan {
  std::string label;
  std::vector<float> weights;         // S shape weights
  Eigen::Matrix3d rotation;           // scan = units_per_mm · (rotation · head + translation)
  Eigen::Vector3d translation;        // mm
  double units_per_mm = 1.0;          // scanner units per mm (ScanOptions::units_per_mm)
  Mesh mesh;                          // scanner coordinates (mm unless units_per_mm ≠ 1), normals and UVs (texture set by caller)
  std::vector<int> location_triangles;  // V: true surface location of each vertex on the ICT face
  RowMatrixX3f location_barycentrics;   // V × 3
  RowMatrixX3f true_positions;          // V × 3, noise-free, head frame (= location on the deformed face)
  int splits = 0, holes = 0;
  int welded = 0;  // triangles closing the mouth opening where the lips touch (weld_lips_mm)
  int folded = 0;  // triangles still folded after relocation (reported; expected 0)
};

// `uv_transform`: UV' = uv · scale + offset applied to the ICT UVs (the texture covers the face's UV box).
SynthScan synthesize_scan(const FaceBasis& face, const MarkerLayout& layout, const VisemeSpec& viseme,
                          const ScanOptions& options, const Eigen::Vector4f& uv_transform);

}  // namespace dh
