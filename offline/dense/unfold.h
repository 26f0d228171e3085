// The dense model smoothed where it folds the skin: its modes where the visemes' α turn triangles over, its
// mean where the reference's noise tangled them (folded_triangles.h).
//
// unfold_modes. Eq. 3 solves each vertex's mode vectors on its own, from that vertex's entries, so their
// noise (a few tenths of a millimetre per viseme) is independent from vertex to vertex. Where the skin's
// triangles are a millimetre or less across (the lip corners, the scan's sliver triangles), that noise moves
// a triangle's corners across each other at a viseme's α: the rendered face shows a dark speck or a crumple
// there. Each round finds the triangles that any viseme's α folds against the mean, and moves the mode
// vectors of their corners (and of the vertices within `rings` rings of them) a step `step` towards their
// mesh neighbours' mean (one Jacobi step of the graph Laplacian, Δu = 0); everywhere else the modes stay as
// solved, and the mean is not touched.
//
// Measured on the sample (`apfel` capture, 512² textures; moving region, correspondence RMS at the same
// physical points; the rim at /m/; folds summed over the 15 visemes' α; the truth's own places fold 213):
// eq. 3 alone 0.643 mm, rim 0.676 mm, 2254 folds; the modes unfolded (4 rounds, rings = 1, in both passes)
// 0.639 mm, 0.629 mm, 556 folds, the lip corners (within 8 mm of the rim's ends) 0.744 -> 0.735 mm, every
// harder set-up 0.7-1.7 % better (tests/dense/test_setup_variants.cpp, test_lip_closure.cpp). Tried on the
// finished model, rounds with rings = 1: 1 round 0.638 mm, rim 0.659, 979 folds; 2: 0.638, 0.648, 711; 4:
// 0.638, 0.634, 613; 8: 0.641, 0.600, 534; 16: 0.644, 0.574, 504. Smoothing every vertex's modes instead
// (Taubin, 1 round) took the folds to 1119 but the moving region to 0.653 mm; smoothing the mean's
// displacement from the reference as well raised it to 0.651 mm for 726 folds.
//
// unfold_mean. The mean has creases of its own: the reference scan's noise tangles its smallest triangles
// (the lip corners, slivers on the forehead), and a triangle whose normal points against its corners' vertex
// normals shows its back, a dark speck, at every α. unfold_mean moves such triangles' corners (and one ring)
// the same way, a Jacobi step of the mean's positions towards their neighbours' mean, round after round.
// Measured on `densehead demo`'s model: 282 such triangles (most at the lip corners), 63 after one round,
// 12 after four (5 when each densification does it). With both: the sample's moving region 0.631 mm, rim
// 0.625 mm, 351 folds, the lip corners 0.650 mm, the triangles' normals against the truth's 26.3° -> 13.7°
// RMS over the moving region and 65.5° -> 28.8° at the lip corners, the whole-sequence lip error 1.85 -> 1.65
// mm; every harder set-up 1.7-3.5 % better.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/mesh.h"

namespace dh {

struct UnfoldOptions {
  int rounds = 4;     // 0 = off
  int rings = 1;      // the smoothed vertices: the folded triangles' corners and this many rings around
  double step = 0.5;  // the Jacobi step towards the neighbours' mean, in (0, 1]
};

struct UnfoldResult {
  long folded_before = 0, folded_after = 0;  // folded triangles summed over the visemes' α
  int rounds = 0;                            // rounds run
  long smoothed = 0;                         // vertex updates over all rounds
  std::string stop_reason;
};

// mean: V × 3 (mm); modes: 3V × q, changed in place; alpha: d × q, the visemes' coefficients; neighbours:
// the mesh's one rings (mesh_adjacency.h); solved (V): the vertices whose modes eq. 3 solved. Only those
// move, towards their solved neighbours only: the rest has no modes yet (the extension past the solved
// region carries the smoothed ones there, densify.h), and averaging with its zeros would pull the solved
// border's motion down. Throws dh::Error on mismatched sizes or a step outside (0, 1].
UnfoldResult unfold_modes(const Eigen::MatrixX3d& mean, const RowMatrixX3i& triangles,
                          const std::vector<std::vector<int>>& neighbours,
                          const std::vector<std::uint8_t>& solved, const Eigen::MatrixXd& alpha,
                          const UnfoldOptions& options, Eigen::MatrixXd* modes);

// mean: V × 3 (mm), changed in place: the triangles whose normal makes more than 90° with the sum of their
// corners' vertex normals (mesh_normals.h) are unfolded as above (UnfoldResult counts those triangles).
UnfoldResult unfold_mean(const RowMatrixX3i& triangles, const std::vector<std::vector<int>>& neighbours,
                         const UnfoldOptions& options, Eigen::MatrixX3d* mean);

}  // namespace dh
