// Physically matched visemes by the paper's affine transfer (§4.2, Fig. 3).
//
// Reference viseme: for each of its vertices M find a facet ABC of the fitted sparse mesh and affine
// coordinates (α, β) such that, with γ = 1 − α − β,
//
//   H = αA + βB + γC,   N(α, β) = αN_A + βN_B + γN_C,   M = H + t·N(α, β)            (Fig. 3)
//
// i.e. HM is collinear with the blended normal. That is 3 non-linear equations in (α, β, t) — the paper's
// 2 unknowns plus the position t along the line, which makes the system square; solved by Newton with a
// backtracking line search from several starts. The facet whose coordinates are inside (α, β, γ ≥ 0) and
// whose |HM| is smallest wins. In every other viseme H′ and N′ come from the same (α, β) on its fitted
// facet A′B′C′, and M′ is where the line H′ + s·N′ meets that scan, nearest to H′ in either direction
// within a maximum distance (Embree). No facet, or no hit, = missing for that viseme.
//
// Everything is in the head frame (mm): scans registered by their fits (T⁻¹ applied).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "dense/normal_slide.h"
#include "dense/sparse_triangulation.h"

namespace dh {

struct FacetCoordinates {
  int facet = -1;       // sparse triangle, -1 = none (outside the sparse coverage)
  double alpha = 0, beta = 0;
  double offset = 0;    // t in M = H + t·N(α,β), N the blended (unnormalised) normal
  double distance = 0;  // |HM| (mm)
  bool extrapolated = false;  // (α, β) outside the facet (a rim vertex beyond the innermost markers)
};

struct NormalTransferOptions {
  int candidate_facets = 12;          // nearest facets (by centroid) tried per vertex
  double inside_tolerance = 1e-3;     // α, β, γ ≥ −tolerance counts as inside
  double max_attach_distance = 12.0;  // |HM| above this (mm) = not covered by the sparse mesh
  double max_hit_distance = 8.0;      // search along the line ±this (mm)
  int newton_iterations = 30;
  // Search along the line from P′ = H′ + t·N′ (t the reference offset) rather than from H′: the same line,
  // but the nearest crossing is then the sheet of skin the reference point lay on.
  bool search_from_prediction = true;
  // The matched point is P′ moved onto the plane of the scan triangle the line hit, not the hit itself: the
  // line runs along the interpolated sparse normal, which leans against the scan's, so the hit lies off P′
  // along the skin by (P′'s distance to the skin) × tan(the lean). The line still chooses the sheet of
  // skin; the plane (the scan's smooth normal at the hit) keeps P′'s place on it. Measured on the moving
  // region, entries against their true points (issue 13): on the sample they slid 0.98 mm RMS along the
  // skin at the hits, where P′ itself is 0.77 mm off along it; the entries' error 1.03 → 0.87 mm (unseen-lips
  // variant 1.14 → 1.03); the models' moving-region error 1.107 → 1.082 mm and 1.423 → 1.358 mm. Without
  // the painted dots (untextured scans, the sparse meshes from the surface fit) 1.578 → 1.595 mm and
  // 1.708 → 1.609 mm. The face normal of the hit triangle instead of the smooth one: 0.91 mm.
  bool onto_hit_plane = true;
  // A vertex outside every facet may follow the nearest one extrapolated (α, β outside it), when its
  // point H is at most this far from the facet in its plane: the mouth rim and the lip band (below) always,
  // every other vertex with extrapolate_uncovered. Measured (issue 13): of the vertices that truly move more
  // than 1 mm, 31 % on the sample and 27 % on the unseen-lips variant were outside the solved region (their
  // error 1.4-1.8 mm RMS where the floor is 0.05-0.35 mm); extrapolating, 18 % and 14 %, and the moving
  // region's correspondence error 1.82 -> 1.71 mm (sample), 1.92 -> 1.86 mm (variant).
  double max_extrapolation_mm = 6.0;
  bool extrapolate_uncovered = true;
  // The mouth rim: a reference vertex on an opening of its surface inside the sparse coverage (a boundary
  // loop other than the border, at least `min_opening_mm` across, mostly covered, the largest such: the mouth) is where skin
  // ends, and in every other viseme it is where that viseme's skin ends too. The affine transfer is wrong
  // there (measured on the sample: rays from the rim hit the viseme's skin 1.5-7 mm from the true point,
  // most on rounded lips, the funnel rolls the rim outward). A rim vertex beyond the innermost markers
  // follows the nearest facet extrapolated (above), and in each viseme it takes the point of the
  // viseme's boundary nearest to P′, on the boundary segments that pass within `rim_snap_mm` of its line
  // H′ + s·N′ (|s| ≤ max_hit_distance) and run the way the rim runs there (the other lip's boundary runs
  // the opposite way: so the upper rim never snaps onto the lower lip). None there: the lips are closed at
  // that point (touching, or welded into one surface by the scanner) and the rim is hidden between them, where no ray can see it; the ray's hit would be the
  // visible skin in front, so the entry is left missing and the densification fills it from the visemes
  // that see it (issue 17).
  // The snapped places are then smoothed along the rim: each one's arc length along the scan's boundary
  // becomes a straight-line fit against the reference rim's arc length over its neighbours within ±this
  // many rim vertices (0 = off). Measured on the sample, rim error at /m/ (window 0 / 2 / 3 / 5 / 7 / 10):
  // 0.87 / 0.82 / 0.80 / 0.79 / 0.81 / 0.82 mm; the unseen-lips variant 1.16 / 1.16 / 1.14 / 1.06 / 1.06 /
  // 1.07 mm.
  bool follow_rim = true;
  double min_opening_mm = 15.0;
  double rim_snap_mm = 3.0;
  int rim_smoothing_window = 5;
  // The lip band (the inner lip): the reference vertices within a surface distance of the rim, the rim
  // itself excepted, that distance this share of the mouth's width (the rim's widest span on the reference;
  // 0 = off). They take no entry in any viseme but the reference: the
  // densification fills them harmonically between the rim and the skin beyond the band (densify.h,
  // MatchedVisemes::inner_lip). On the inner lip the affine transfer is as wrong as on the rim, and more:
  // at /m/ on the unseen-lips variant its rays land 1.9-2.8 mm from the true points where the rim's snapped
  // entries are 0.7 mm off, and least squares over the visemes carries that error into every shape.
  // Measured against session 8's band (rays started where the rim says the lips went, band vertices outside
  // every facet extrapolating the nearest one): /m/ opening (share of /a/'s) on the variant 1.4 → 0.2 %,
  // with the lip-spanning triangles kept 2.3 → 1.0 %; moving-region RMS at the same physical points,
  // sample 1.714 → 1.588 mm, variant 1.852 → 1.725 mm; whole-sequence RMS 1.076 → 1.005 mm. The open
  // rounded visemes open a little more than their scans (sample /o/ 41 → 46 %, scan 36 %). Filling within
  // 3 / 6 / 8 mm of the rim instead: variant /m/ 1.4 / 0.8 / 0.4 %; a 14 mm band opens the open visemes
  // further from their scans (sample /i/ 23 %, scan 9 %).
  // Since the second pass looks for the band's skin from the first model (first_model_entries.h), a wider
  // band does better where the markers are spread (moving region, correspondence RMS, mm, by band width;
  // sample / unseen-lips variant / face × 1.2 / face × 0.8):
  //   10 mm: 0.880 / 1.137 / 1.220 / 0.725;  11: 0.859 / 1.109 / 1.212 / 0.733;  12: 0.858 / 1.081 / 1.208
  //   / 0.732;  13: 0.867 / 1.054 / 1.200 / 0.746;  14: 0.887 / 1.043 / 1.195;  16: 0.933 / 1.043 / 1.209;
  //   18: 0.999 / 1.049;  22: 1.138 / 1.145;  30: 1.541 / 1.520 mm (/m/ 7 % open on the sample).
  // On the variant the skin 5-10 mm from the rim was the worst (1.95 mm, 31 % of the squared error): the
  // transfer's entries beyond the band were 1.53 mm off there, the rim's 0.93 mm, and the fill between them
  // took after the worse. The best width follows the face's size (× 1.2 best near 14 mm, × 0.8 near 10), so
  // it is a share of the mouth's width: 0.26 of the sample's 45.4 mm is 11.8 mm.
  double lip_band_of_mouth_width = 0.26;
  // The line's origin from the markers' gradients (issue 13): H′ = Σ_k w_k (A′_k + ½ G_k (H − A_k)) over the
  // facet's corners k with weights w = (α, β, γ), G_k the least-squares map of marker k's edges from the
  // reference's sparse mesh onto the viseme's, with a ridge of `gradient_ridge` × their mean squared length
  // towards the identity (it settles the normal, which the edges on the skin do not span, and damps the
  // dots' noise). Why ½: for a motion f with Hessian D the affine transfer Σ_k w_k f(A_k) is off by
  // +½ Σ_k w_k (A_k − H)ᵀ D (A_k − H), and the blend of the corners' linear extrapolations Σ_k w_k (f(A_k) +
  // ∇f(A_k)(H − A_k)) by −½ the same; their mean is exact to second order (the flat sheet's bending in
  // tests/dense/test_transfer_lines.cpp: 0.1525 → 0.0019 mm). On an affine motion all three agree. Measured
  // (moving region, correspondence RMS, with the normal test below; sample / unseen-lips variant / face ×
  // 1.2 / × 0.8): no gradients 0.861 / 0.938 / 1.097 mm; share ½ 0.850 / 0.932 / 1.087 / 0.706; share 1 (the
  // extrapolations alone) 0.847 / 0.928 / 1.085 / 0.704. The interpolated markers' error there is not the
  // facets' curvature but the skin's motion between the markers at a finer scale, which no marker sees.
  bool blend_marker_gradients = true;
  double gradient_ridge = 0.05;
  double gradient_share = 0.5;
  // Normal agreement (issue 13): a crossing is refused when the scan's normal there turns from the
  // reference vertex's normal, carried over by the turn of the blended sparse normal (N → N′), by more than
  // this factor × the median of that angle over the viseme's crossings (0 = no test). Both normals are
  // vertex normals averaged over `normal_smoothing_rings` rings of neighbours: the scans' noise tilts a
  // one-ring normal by several degrees. Where the interpolated markers misplace the line (the skin under the
  // nose, far off its facets, as the lips round: 1.2 % of the sample's entries lie over 3 mm from their
  // true points, 2.5 % at face × 1.2, and carry 50-75 % of the rounded visemes' squared error there), the
  // line meets the scan where it faces another way. The median is 3-4° on the samples, so the limit ~10°,
  // and 10-20 % of the crossings are refused; the densification fills those entries from the other visemes
  // and the second pass (first_model_entries.h). Measured (as above, with the gradients):
  //   no test 0.844 / 1.080 / 1.179 / 0.708;  a fixed 30°, one ring: 0.842 / 1.042 / 1.142 / 0.707;
  //   10°, one ring: 0.895 / 0.952 / 1.096 / —;  10°, 3 rings: 0.841 / 0.925 / 1.073 / 0.704;
  //   7°, 3 rings: 0.964 / 0.924 / 1.044 / 0.820 (too many refused: vertices fall out of the solved region);
  //   the defaults (3 × the median, at least 10°; gradients at share ½): 0.850 / 0.932 / 1.087 / 0.706 mm.
  double normal_agreement_factor = 3.0;
  double min_normal_angle_deg = 10.0;
  int normal_smoothing_rings = 3;
  // Each kept crossing slid along the scan towards where the scan's normal (the same smooth normals) is the
  // expected one (normal_slide.h).
  NormalSlideOptions slide;
};

// Solves M = H(α,β) + t·N(α,β) for one facet. Returns false when no start converges.
bool solve_facet_coordinates(const Eigen::Vector3d& M, const Eigen::Matrix3d& corners /* cols A B C */,
                             const Eigen::Matrix3d& normals /* cols N_A N_B N_C */, int iterations,
                             double* alpha, double* beta, double* t);

// Facet and coordinates of every vertex of `vertices` (V × 3) on the sparse mesh `sparse` (N × 3) with
// per-vertex `sparse_normals` (N × 3). A vertex inside no facet stays uncovered, unless `extrapolate` (V,
// optional) marks it: then it takes the nearest facet within options.max_extrapolation_mm, extrapolated.
// Vertices are processed over `threads` workers (0 = all cores; results do not depend on it).
std::vector<FacetCoordinates> attach_to_sparse_mesh(const RowMatrixX3f& vertices, const Eigen::MatrixX3d& sparse,
                                                    const Eigen::MatrixX3d& sparse_normals,
                                                    const SparseTriangles& triangles,
                                                    const NormalTransferOptions& options = {}, int threads = 2,
                                                    const std::vector<std::uint8_t>* extrapolate = nullptr);

// The scan's smooth unit normal at `hit`, a point of its triangle f: its vertex `normals` blended by the
// hit's barycentric weights; zero where that vanishes or f < 0.
Eigen::Vector3d normal_at_hit(const Eigen::Vector3d& hit, int f, const RowMatrixX3f& positions,
                              const RowMatrixX3i& triangles, const RowMatrixX3f& normals);

// Unit vertex normals (V × 3) averaged `rings` times with their triangles' other corners' (0 = `normals`
// as given; an interior edge's neighbour counts twice).
RowMatrixX3f smoothed_vertex_normals(const RowMatrixX3i& triangles, const RowMatrixX3f& normals, int rings);

// Point p moved onto the scan's tangent plane at `hit`, a point of its triangle f (the smooth normal there:
// the scan's vertex `normals` blended by the hit's barycentric weights); p itself where that normal vanishes
// or f < 0. The matched point of a line through p that crossed the scan at `hit` (onto_hit_plane above).
Eigen::Vector3d onto_tangent_plane(const Eigen::Vector3d& p, const Eigen::Vector3d& hit, int f,
                                   const RowMatrixX3f& positions, const RowMatrixX3i& triangles,
                                   const RowMatrixX3f& normals);

// One viseme as seen by the transfer: its fitted sparse shape and its scan, both in the head frame.
struct TransferViseme {
  Eigen::MatrixX3d sparse;  // N × 3, fitted sparse mesh X̄ + U α
  const RowMatrixX3f* positions = nullptr;   // scan vertices, head frame
  const RowMatrixX3i* triangles = nullptr;   // scan triangles
  std::string name;                          // for messages: the scan's file or label (optional)
};

struct MatchedVisemes {
  std::vector<FacetCoordinates> coordinates;            // V (reference vertices)
  std::vector<Eigen::MatrixX3d> positions;              // d × (V × 3), head frame; rows valid where present
  std::vector<std::vector<std::uint8_t>> present;       // d × V
  std::vector<double> hit_rate;                         // d: lines that met the scan (refused ones too) /
                                                        //    covered reference vertices (inner lip aside)
  int covered = 0;                                      // reference vertices with a facet
  int extrapolated = 0;                                 // of them, rim vertices following a facet extrapolated
  std::vector<std::uint8_t> on_rim;                     // V: reference vertex on the mouth rim (follow_rim)
  std::vector<std::uint8_t> inner_lip;                  // V: the lip band (lip_band_of_mouth_width): no
                                                        //    entries but the reference's; not in hit_rate
  int inner_lip_count = 0;
  double mouth_width_mm = 0, lip_band_mm = 0;           // the rim's widest span, and the band's width
  std::vector<int> rim_snapped, rim_hidden;             // d: rim entries taken from the viseme's boundary,
                                                        //    and left missing (no boundary near: closed)
  std::vector<std::vector<std::uint8_t>> refused;       // d × V: lines that met the scan where its normal
                                                        //    disagreed (normal_agreement_factor): not
                                                        //    present, their places in positions (densify.h
                                                        //    takes them back where a vertex has too few)
  std::vector<double> slide_rms_mm;                     // d: how far the kept crossings slid (RMS, mm; slide)
};

// reference: index into visemes; reference_vertices: its scan vertices (head frame). Visemes are processed
// in parallel over `threads` workers (0 = all cores; results do not depend on it). An error in one viseme
// (its scan refused by the ray caster) is rethrown here, after every worker has stopped.
MatchedVisemes transfer_visemes(const std::vector<TransferViseme>& visemes, int reference,
                                const SparseTriangles& triangles, const NormalTransferOptions& options = {},
                                int threads = 2);

}  // namespace dh
