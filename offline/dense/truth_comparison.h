// A dense model against a known truth at the same physical points (issue 13): every viseme rebuilt through
// the model with its own α, against where each model vertex (a reference scan vertex) truly is at that
// viseme. Correspondence, not point-to-surface: a vertex that slides along the skin is as wrong as one that
// leaves it, and a median over the whole face hides the mouth, so the errors are given over the region that
// moves too (vertices whose true places differ by more than 2 mm between some two visemes), split along the
// true surface's normal and across it (sliding), per viseme and over all, with their 95th percentile.
//
// Against two floors, each eq. 3 (paper §4.1) solved per vertex by least squares over the visemes on
// G = [1 β], β the visemes' α, with no prior:
//   - the perfect-transfer floor: from the points a perfect transfer would match on the scans as they are
//     (each vertex's true place on each scan's surface, noise and all; the reference's own vertices at the
//     reference). What a model built from these scans could reach at best, were every entry found at its
//     physical point.
//   - the floor from the true places themselves: as if the scans had no noise, the reference's included.
//     Each reference vertex lies off its true place by the scanner's noise (0.5 mm RMS in the sample, σ 0.3
//     mm per axis), and no model built on those vertices can know by how much along the skin; so this floor
//     sits below what any such model can reach (on the sample's rim at /m/ 0.21 mm, where a perfect
//     transfer gives 0.44 mm).
// And, given the models of leave-one-viseme-out (BuildResult::held_out_shapes), the same errors for each
// viseme rebuilt by the model that did not see it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "dense/densify.h"

namespace dh {

// One viseme's truth, in the model's head frame (mm), V × 3 each, V the model's vertices.
struct VisemeTruth {
  std::string label;
  Eigen::MatrixX3d places;       // each model vertex's true place at this viseme
  Eigen::MatrixX3d scan_points;  // where a perfect transfer would match it on this viseme's scan as it is
};

// A viseme rebuilt by a model built without it (leave-one-viseme-out, BuildResult::held_out).
struct HeldOutShape {
  Eigen::MatrixX3d shape;            // V × 3, head frame, at the viseme's α
  std::vector<std::uint8_t> solved;  // V: the vertices that model solved (it carries nothing past them)
};

struct CorrespondenceOptions {
  double moving_mm = 2.0;  // the moving region: true places more than this apart between some two visemes
};

// RMS, 95th percentile, and the RMS of the part along the true normal and of the part across it (mm).
struct ErrorSummary {
  long entries = 0;  // vertex × viseme pairs
  double rms_mm = 0, p95_mm = 0, normal_mm = 0, sliding_mm = 0;
};

struct VisemeCorrespondence {
  std::string label;
  ErrorSummary all, moving;                   // the model at this viseme's α
  double floor_mm = 0, transfer_floor_mm = 0;  // the floors' RMS over the moving region
  // The shading: the RMS angle (degrees) between each triangle's normal on the model and on the true places,
  // over the triangles whose corners all move; and the same for the perfect-transfer floor.
  double normal_angle_deg = 0, transfer_floor_normal_angle_deg = 0;
  ErrorSummary held_out_moving;               // the model built without this viseme, over the moving vertices
                                              // it solved (entries 0: not given)
};

struct CorrespondenceReport {
  int vertices = 0, moving_vertices = 0;
  ErrorSummary all, moving, held_out_moving;   // over every viseme
  double floor_mm = 0, transfer_floor_mm = 0;  // the floors' RMS over the moving region and every viseme
  double normal_angle_deg = 0, transfer_floor_normal_angle_deg = 0;  // the shading, as above, every viseme
  std::string worst_viseme;                    // largest moving-region RMS
  std::vector<VisemeCorrespondence> visemes;
  double transfer_floor_ratio() const { return transfer_floor_mm > 0 ? moving.rms_mm / transfer_floor_mm : 0; }
  double floor_ratio() const { return floor_mm > 0 ? moving.rms_mm / floor_mm : 0; }
};

// Eq. 3 without a prior: per vertex, the least squares of its `points` (d matrices V × 3) over the visemes on
// G = [1 β] (beta: d × q), evaluated at viseme `at`'s row of G (V × 3).
Eigen::MatrixX3d least_squares_floor(const Eigen::MatrixXd& beta, const std::vector<Eigen::MatrixX3d>& points, int at);

// The vertices whose places (d matrices V × 3) differ by more than `mm` between some two visemes.
std::vector<int> moving_vertices(const std::vector<Eigen::MatrixX3d>& places, double mm);

// Where a perfect transfer would match each true place on one scan as it is: `places` (V × 3) located on the
// scan's noise-free surface (`true_positions`, its `triangles`; the same frame), the scan's point there blended
// from its `noisy` vertices (that frame too) by the same barycentrics. A place farther than `missing_mm`
// from that surface has no skin in the scan (a hole, past its border): the place itself stands in, counted in
// `missing` (optional), so a floor from these points errs low.
Eigen::MatrixX3d points_on_scan(const Eigen::MatrixX3d& places, const RowMatrixX3f& true_positions,
                                const RowMatrixX3i& triangles, const RowMatrixX3f& noisy, double missing_mm = 0.5,
                                long* missing = nullptr);

// The model (`dense` at each viseme's row of `alpha`, d × q) against `truth` (d visemes, in the same order);
// triangles: the model's (the true normals are taken on the true places with them); held_out: d, each the
// viseme rebuilt without it, or empty. Throws dh::Error when the counts disagree.
CorrespondenceReport compare_with_truth(const DensifyResult& dense, const Eigen::MatrixXd& alpha,
                                        const std::vector<VisemeTruth>& truth, const RowMatrixX3i& triangles,
                                        const std::vector<HeldOutShape>& held_out = {},
                                        const CorrespondenceOptions& options = {});

}  // namespace dh
