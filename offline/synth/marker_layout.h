// MarkerLayout: where the painted markers sit on the face, each an ICT triangle + barycentrics, so it
// follows the deforming surface. Like the paper's talker (§2): 209 markers on the part of the face that
// speech moves, 45 of them on the lips (outer and inner contours, upper and lower), denser where the face
// moves, plus rigid HEAD* markers on forehead, temples and nose bridge for head-motion compensation.
// The layout is fixed (it does not depend on the seed): every sequence of the sample talker has the same
// markers, as a real talker's paint does.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/marker_sequence.h"
#include "synth/face_basis.h"

namespace dh {

enum class MarkerRegion : int { Head, Face, LipUpperOuter, LipLowerOuter, LipUpperInner, LipLowerInner };
const char* region_name(MarkerRegion region);  // "head", "face", "lip_upper_outer", …
inline bool is_lip(MarkerRegion r) { return r != MarkerRegion::Head && r != MarkerRegion::Face; }

// Where the lip markers go. Contour: along the outer (vermilion) and inner (mouth opening) lip contours, as
// the paper's talker was painted. Spread: the same number spread over the lips' most moving skin at points
// inside triangles, none on a contour on purpose (how a marker set placed without the paper's care looks).
enum class LipPlacement { Contour, Spread };
// Where the rigid markers go. Spread: forehead, temples and nose bridge, as far apart as the rigid part of
// the face allows. Forehead: on the forehead only (a headband set-up).
enum class HeadPlacement { Spread, Forehead };

struct MarkerLayoutOptions {
  LipPlacement lip_placement = LipPlacement::Contour;
  HeadPlacement head_placement = HeadPlacement::Spread;
  int upper_outer = 13, lower_outer = 12, upper_inner = 10, lower_inner = 10;  // 45 on the lips
  int head = 12;                      // rigid HEAD01… markers
  double head_max_motion_mm = 0.1;    // … where no mouth shape moves the face more than this (at weight 1)
  int face = 152;                     // on the moving face (209 in all)
  double lip_rim_clearance_mm = 3.0;  // Spread: no lip marker closer than this to the mouth opening
  int candidate_points = 20000;       // surface samples the face markers are chosen from
  double min_motion_mm = 0.3;         // the face markers cover the part that moves at least this much
  double density_exponent = 0.35;     // spacing ∝ (motion + 3 mm)^-exponent: denser where it moves
};

struct MarkerLayout {
  std::vector<std::string> labels;    // N
  std::vector<MarkerRegion> regions;  // N
  std::vector<int> triangles;         // N ICT triangles
  RowMatrixX3f barycentrics;          // N × 3
  RowMatrixX3f neutral;               // N × 3 positions on the neutral face (mm)
  Eigen::VectorXf max_displacement;   // N: largest displacement over the shapes at weight 1 (mm)
  // Marker basis: position(w) = neutral + Σ_k w_k deltas[k], evaluated from the face at the markers.
  std::vector<RowMatrixX3f> deltas;   // S × (N × 3)
  float left_sign = -1.0f;            // sign of x on ICT's "_L" side (where mouthSmile_L pulls)

  int marker_count() const { return static_cast<int>(labels.size()); }
  std::vector<int> head_markers() const;
  std::vector<int> lip_markers() const;
  // T × 3N positions (head frame, mm) for T × S weights.
  RowMatrixXf positions(const RowMatrixXf& weights) const;
};

MarkerLayout make_marker_layout(const FaceBasis& face, const MarkerLayoutOptions& options = {});

// Lip landmark vertices of the ICT face (iBUG-68 points 48–67, from ICT vertex_indices.json).
struct LipLandmarks {
  std::vector<int> upper_outer, lower_outer;  // corner to corner, left (x < 0) to right
  int inner_corner_left = 0, inner_corner_right = 0, inner_upper_mid = 0, inner_lower_mid = 0;
};
const LipLandmarks& ict_lip_landmarks();
// iBUG-68 brow points 17–26 (the texture darkens brows there).
const std::vector<int>& ict_brow_landmarks();

}  // namespace dh
