// ctest: one-process, release-only
// Issue 4 validation on the sample dataset (offline/synth): the whole build on a short capture, checked
// against the ground truth: ICP poses, transfer hit rate and accuracy, leave-one-viseme-out errors, a
// whole sequence synthesized from the other capture (`facial`) against an oracle dense PCA, and the
// extension past the solved region (the coverage border). All cases share one synthesized sample and one
// build (one process).
// KNOWN GAPS against issue 4's targets: every scan's pose is within 0.5 deg / 1 mm, but the transfer of the
// rounded visemes (u y 2) stays below 98 % hits (misses at the mouth opening, see that case); the
// whole-sequence RMS is far from 2x the (noise-free) oracle (its case prints a ladder of better-informed
// models that shows where the gap comes from). The cases assert the bounds reached today, so a regression
// fails them.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <span>

#include "common/dense_decompositions.h"
#include "common/error.h"
#include "common/surface_distance.h"
#include "dense/build_model.h"
#include "dense/built_sample.h"
#include "dense/closest_point.h"
#include "dense/correspondence_measures.h"
#include "dense/densify.h"
#include "dense/folded_triangles.h"
#include "dense/lip_closure_measures.h"
#include "dense/synthetic_face.h"
#include "synth/build_truth.h"
#include "synth/sample_dataset.h"
#include "synth/sample_truth.h"

using namespace dh;
using namespace dh::test;

namespace {

double pct(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

SynthOptions synth_options(const std::string& capture, bool scans, int frames) {
  return sample_synth_options(capture, scans, frames);
}

using Sample = BuiltSample;

const Sample& sample() {
  static const Sample s = build_sample(synth_options("apfel", true, 2400));
  return s;
}

Eigen::Vector3d location(const FaceBasis& face, const RowMatrixX3f& x, int tri, const Eigen::Vector3f& b) {
  return surface_location(face, x, tri, b);
}

// Past the solved region of `dense` (its extension, densify.h), each mode at 3σ: the maximum principle
// (|mode| ≤ weight × the largest over the solved vertices, per axis), and the largest displacement gradient
// along an edge that touches an unsolved vertex well within the largest over the solved face's own edges.
void check_smooth_past_solved(const Sample& s, const DensifyResult& dense, const char* name) {
  const RowMatrixX3i& tris = s.build.model.mean.triangles;
  const SparseModel& m = s.build.sparse.model;
  const Eigen::Index V = dense.weight.size();
  for (int k = 0; k < m.mode_count(); ++k) {
    Eigen::Vector3d bound = Eigen::Vector3d::Zero();  // the largest |mode| over the solved vertices, per axis
    for (Eigen::Index v = 0; v < V; ++v)
      if (dense.solved[v]) bound = bound.cwiseMax(dense.modes.block<3, 1>(3 * v, k).cwiseAbs());
    double worst = 0;  // the largest excess over the maximum principle's bound, mm per unit α
    for (Eigen::Index v = 0; v < V; ++v)
      if (!dense.solved[v])
        worst = std::max(worst, (dense.modes.block<3, 1>(3 * v, k).cwiseAbs() - dense.weight[v] * bound).maxCoeff());
    CHECK(worst <= 1e-9 * bound.maxCoeff());
    double inside = 0, across = 0;
    for (Eigen::Index f = 0; f < tris.rows(); ++f)
      for (int e = 0; e < 3; ++e) {
        const int p = tris(f, e), r = tris(f, (e + 1) % 3);
        const double length = (dense.mean.row(p) - dense.mean.row(r)).norm();
        if (length < 1e-6) continue;
        const double jump =
            3 * m.sigma[k] * (dense.modes.block<3, 1>(3 * p, k) - dense.modes.block<3, 1>(3 * r, k)).norm() / length;
        double& largest = dense.solved[p] && dense.solved[r] ? inside : across;
        largest = std::max(largest, jump);
      }
    std::printf("  %s, mode %d at 3 sigma: largest displacement gradient along an edge: inside %.3f, touching an "
                "unsolved vertex %.3f (mm/mm)\n", name, k + 1, inside, across);
    // Reached: 0.06x-0.56x (mode 1, the jaw: 1.66 and 0.98 against 10.7 and 15.4 mm/mm; the largest, mode 7
    // of the first model: 0.454 against 0.808). The 10 mm smoothstep fall-off the extension replaced reached
    // 1.55x at mode 1 (its chin motion faded over the band), and a coarse-to-fine slide of 2 steps put one
    // border edge at 2.9x (2.17 against 0.74). The bound was 0.4x until the modes were smoothed where they
    // fold (unfold.h): that took the inside's largest edges, single spikes, down (mode 7 of the first
    // model 1.607 -> 0.808 mm/mm) and left every edge at the border as it was (0.454).
    CHECK(across <= 0.6 * inside);
  }
}

}  // namespace

TEST_CASE("sample dataset: ICP recovers every scan's rigid transform") {
  const Sample& s = sample();
  double worst_r = 0, worst_t = 0, worst_rms = 0;
  for (size_t i = 0; i < s.data.scans.size(); ++i) {
    const auto& truth = s.data.scans[i];
    const ScanFitResult& f = s.build.visemes[i].fit;
    // Truth in the model frame: scan = R_s head + t_s, head = G_Rᵀ(model − G_t).
    const Eigen::Matrix3d R = truth.rotation * s.G_R.transpose();
    const Eigen::Vector3d t = truth.translation - R * s.G_t;
    const double rot = test::rotation_error_degrees(f.rotation, R), tr = (f.translation - t).norm();
    std::printf("  scan %-7s rotation error %.3f deg, translation error %.3f mm, ICP rms %.3f mm, inliers %.0f %%\n",
                truth.label.c_str(), rot, tr, f.rms, 100 * f.inlier_fraction);
    worst_r = std::max(worst_r, rot), worst_t = std::max(worst_t, tr), worst_rms = std::max(worst_rms, f.rms);
    // Issue 4's target for every scan, from its arbitrary starting pose.
    CHECK_MESSAGE(rot < 0.5, "scan " << truth.label);
    CHECK_MESSAGE(tr < 1.0, "scan " << truth.label);
    CHECK(f.ok);
  }
  std::printf("ICP (sample): worst rotation error %.3f deg, worst translation error %.3f mm, worst rms %.3f mm\n",
              worst_r, worst_t, worst_rms);
  // Scan noise is 0.3 mm per axis; a fit above the failure threshold (1 mm) would be an error.
  CHECK(worst_rms < 0.6);
}

TEST_CASE("sample dataset: transfer hit rate and matched points on the true surface location") {
  const Sample& s = sample();
  const auto& m = s.build.matched;
  const int ref = s.build.reference;
  const auto& rscan = s.data.scans[ref];
  const std::vector<int> lips = s.data.layout.lip_markers();
  // Distance (mm) from each reference vertex's true location on the neutral face to the nearest lip marker
  // (as placed in the capture's first frame: a few mm from neutral, enough for a 10 mm radius).
  std::vector<double> to_lips(m.coordinates.size(), 1e9);
  for (size_t v = 0; v < m.coordinates.size(); ++v) {
    const Eigen::Vector3d p = location(s.data.face, s.data.face.neutral, rscan.location_triangles[v],
                                       rscan.location_barycentrics.row(v).transpose());
    for (int l : lips)
      to_lips[v] = std::min(
          to_lips[v], (s.data.markers_head.block<1, 3>(0, 3 * l).cast<double>().transpose() - p).norm());
  }
  int good = 0;  // issue target for every viseme: hit rate >= 98 % and median <= 1 mm
  std::vector<double> refused_all, kept_all;
  int misses = 0, misses_at_lips = 0, misses_off_scan = 0;
  for (size_t j = 0; j < s.data.scans.size(); ++j) {
    if (static_cast<int>(j) == ref) continue;
    const auto& scan = s.data.scans[j];
    const RowMatrixX3f X = s.data.face.deformed(scan.weights);
    const MeshSurface surface(scan.mesh.positions, scan.mesh.triangles);  // scanner coordinates
    std::vector<double> err, refused_err;
    int miss = 0, at_lips = 0, off_scan = 0, covered = 0, refused = 0;
    for (size_t v = 0; v < m.coordinates.size(); ++v) {
      // The mouth rim follows the scans' boundary, or is left missing where the lips close (issue 17, its own
      // case below): this case measures the ray transfer.
      // Vertices beyond every facet that follow one extrapolated (normal_transfer.h): not counted.
      // Nor the inner lip, which takes no transferred entry (it follows the rim, normal_transfer.h).
      if (m.coordinates[v].facet < 0 || m.on_rim[v] || m.coordinates[v].extrapolated || m.inner_lip[v]) continue;
      ++covered;
      if (s.build.transferred[j][v]) {  // the transfer's own entries (not the second pass's)
        const Eigen::Vector3d truth = model_frame_location(s, s.data.face, X, static_cast<int>(v));
        err.push_back((m.positions[j].row(v).transpose() - truth).norm());
        continue;
      }
      // Met the scan where its normal disagreed: its place kept, unless the second pass replaced it (the
      // vertex left unsolved, its entries looked for from the first model).
      if (s.build.matched.refused[j][v]) {
        if (!m.present[j][v]) {
          const Eigen::Vector3d truth = model_frame_location(s, s.data.face, X, static_cast<int>(v));
          refused_err.push_back((m.positions[j].row(v).transpose() - truth).norm());
        }
        ++refused;
        continue;
      }
      // A miss: is the point there to be found (not in a hole or past the scanned area), and where is it?
      const Eigen::Vector3d p = location(s.data.face, X, rscan.location_triangles[v],
                                         rscan.location_barycentrics.row(v).transpose());
      const ClosestPointHit hit = surface.bvh.closest((scan.rotation * p + scan.translation).cast<float>());
      ++miss;
      off_scan += std::sqrt(hit.distance_squared) > 1.0f || surface.on_boundary(hit);
      at_lips += to_lips[v] < 10.0;
    }
    const double hit_rate = 1.0 - static_cast<double>(miss) / std::max(1, covered);
    const double refused_share = static_cast<double>(refused) / std::max(1, covered);
    std::printf(
        "  viseme %-7s hit rate %.2f %%, matched-point error median %.3f mm, p95 %.3f mm; %d misses: %d "
        "within 10 mm of a lip marker, %d whose true point is not on the scan; %d refused (%.1f %%), the "
        "points of the %zu not replaced by the second pass off by median %.3f mm, p95 %.3f mm\n",
        scan.label.c_str(), 100 * hit_rate, pct(err, 0.5), pct(err, 0.95), miss, at_lips, off_scan,
        refused, 100 * refused_share, refused_err.size(), pct(refused_err, 0.5), pct(refused_err, 0.95));
    refused_all.insert(refused_all.end(), refused_err.begin(), refused_err.end());
    kept_all.insert(kept_all.end(), err.begin(), err.end());
    // The normal agreement test (normal_transfer.h) refuses a share of the crossings, the ones that lie
    // farther from their true points.
    CHECK_MESSAGE(refused_share < 0.25, "viseme " << scan.label);
    good += hit_rate >= 0.98 && pct(err, 0.5) <= 1.0;
    misses += miss, misses_at_lips += at_lips, misses_off_scan += off_scan;
    // Bounds reached (target 98 % / 1 mm): the rounded visemes (u y 2) miss around the mouth. Measured
    // (session 4): at most misses the ray origin's nearest scan point is on the rim of the mouth opening and
    // the interpolated sparse normal N' is 50-90 deg from the skin's normal there: on lips rolled and pushed
    // forward the line runs along the skin and past the rim. Longer searches (12 / 16 mm instead of 8), the
    // scan's normals at the markers instead of the sparse mesh's, or the fitted markers snapped onto the scan
    // did not lift the rounded visemes to 98 % (u: 92.6 / 95.8, 91.1, 88.7-91.1 %) and cost accuracy.
    CHECK_MESSAGE(hit_rate >= 0.88, "viseme " << scan.label);
    CHECK_MESSAGE(pct(err, 0.5) <= 1.25, "viseme " << scan.label);
  }
  std::printf(
      "transfer (sample): %d of %zu visemes with hit rate >= 98 %% and median <= 1 mm; of %d misses %d "
      "within 10 mm of a lip marker, %d with the true point not on the scan (holes, scan border)\n",
      good, s.data.scans.size() - 1, misses, misses_at_lips, misses_off_scan);
  // 4 (2098 misses, 1300 of them within 10 mm of a lip marker) while the lip band cast rays; since it
  // follows the rim instead (normal_transfer.h) 9 of 14 (985 misses, 45 at the lips): the lips, where most
  // misses were, cast no rays but the rim's snap. The misses left are spread over the face; a fifth are
  // points the scan lacks (its holes and border).
  std::printf("transfer (sample): refused crossings' error median %.3f mm, p95 %.3f mm; kept %.3f, %.3f mm\n",
              pct(refused_all, 0.5), pct(refused_all, 0.95), pct(kept_all, 0.5), pct(kept_all, 0.95));
  // Measured: median 0.786 against 0.557 mm, p95 3.97 against 1.13 mm.
  CHECK(pct(refused_all, 0.5) > 1.3 * pct(kept_all, 0.5));
  CHECK(pct(refused_all, 0.95) > 2.5 * pct(kept_all, 0.95));
  CHECK(good >= 8);
  CHECK(misses <= 1100);
  CHECK(misses_at_lips < misses / 10);
  CHECK(misses_off_scan < misses / 3);
}

TEST_CASE("sample dataset: the lips close at /m/ and the mouth rim reaches its true place (issue 17)") {
  const Sample& s = sample();
  const auto truth = true_viseme_locations(s);
  const std::vector<int> rim = mouth_rim_vertices(s);
  const int a = s.build.reference, m = viseme_index(s, "m");
  REQUIRE(m >= 0);
  const LipClosureReport r = report_lip_closure(s, truth, rim, a, m, "sample");
  print_rim_entries(s, truth, rim, m);
  print_rim_ladder(s, truth, rim, m);
  // The second pass (first_model_entries.h) finds most of the lip band's skin from the first model, and
  // most of the skin's past the solved region.
  const FirstModelEntryCount& band = s.build.second_pass_band;
  const FirstModelEntryCount& skin = s.build.second_pass_skin;
  std::printf("  second pass: lip band %ld of %ld entries found from the first model, %d of %d vertices left to the "
              "fill; past the solved region %ld of %ld (%d vertices)\n",
              band.entries, band.sought, s.build.dense.inner_lip_filled, s.build.matched.inner_lip_count,
              skin.entries, skin.sought, skin.vertices);
  CHECK(band.entries >= 0.9 * static_cast<double>(band.sought));
  CHECK(skin.entries >= 0.8 * static_cast<double>(skin.sought));
  // The rounded visemes open further than their scans (u 29 / 9 %, y 26 / 12 %): the printed ladders put it
  // in the lip band's fill (u: 26 % with the rim at its true place, 11 % with the whole 10 mm band there).
  for (const char* l : {"u", "y", "o"}) print_opening_with_true_band(s, truth, viseme_index(s, l));
  // The front view of the model rebuilt at /m/ shows none of the /a/ opening; the rim is where it should be.
  CHECK(r.m_open <= 0.01);
  CHECK(r.rim.within_2mm >= 0.98);
  // Target 2x the floor: reached (0.65 mm, 1.69x, floor 0.38 mm) until the scans' α came from the painted
  // dots (marker_dot_fit.h). Since then the floor is 0.21 mm (β closer to the truth; the floor is eq. 3 with
  // this build's β) and the rim 0.68 mm, 3.33x: the rim's own error hardly moved, its floor did. With the
  // rim's prior weight 0.1 instead of 1: 0.62 mm, 3.0x, but the whole-sequence lip error 2.18 -> 2.49 mm.
  // Now 0.67 mm, 3.26x (the rim snapping to the boundary point nearest its prediction). What is left (the
  // printed ladder): the rim entries' own error, most of it along the rim, and the prior: with every rim
  // entry at its true place the rim at /m/ is 0.54 mm at prior weight 1, 0.43 at 0.3, 0.32 at 0.1 and 0.17
  // without; with the entries as they are, 0.67 / 0.63 / 0.59 / 0.59 mm. So 2x (0.42 mm) needs both.
  // Earlier: with the rim's entries judged by the outlier tests (9 of 74 good ones dropped at /m/) 0.79 mm;
  // over 83 "rim" vertices, the rim snapping onto either lip: 1.23 mm, 87 %; before the rim followed the
  // scans' boundary: 2.84 mm on the 74 vertices of the ICT opening.
  // Issue 17's target: within 2x the perfect-transfer floor (eq. 3 from the points a perfect transfer would
  // match on the scans as they are, the reference's own vertices included: perfect_transfer_points). It is
  // 0.44 mm: 0.67 mm is 1.51x. The floor from the true places (0.21 mm) assumes scans without noise; the
  // reference's own rim vertices, the /a/ entries, are 0.5 mm RMS from their true places.
  CHECK(r.rim.error_rms_mm <= 0.72);
  CHECK(r.rim.error_rms_mm <= 2.0 * r.rim.transfer_floor_rms_mm);
  CHECK(r.rim.error_rms_mm <= 3.45 * r.rim.floor_rms_mm);
  // The open visemes (scan ≥ 30 %) keep openings close to their scans' (e 50/46, 9 55/55, S 34/35 %). The
  // rounded ones under 30 % open further: u 17/9, y 17/12 (29/9 and 26/12 before the dots).
  CHECK(r.worst_open_difference <= 0.12);
}

TEST_CASE("sample dataset: dense error at the same physical points over the moving region, against the floor") {
  const Sample& s = sample();
  const CorrespondenceMeasures c = report_correspondence(s, true_viseme_locations(s), "sample");
  // Issue 13's target is 2x the floor: reached. Measured: 0.643 mm RMS over 3606 moving vertices (0.381
  // along the normal, 0.518 sliding); the perfect-transfer floor (perfect_transfer_points: the scans as they
  // are) 0.416 mm, 1.55x; the floor from the true places (scans without noise) 0.284 mm, 2.27x (0.377 /
  // 0.521 before the entries whose texture correlated nowhere were left out, texture_slide.h). Our
  // densification handed a perfect transfer's points reaches 0.57 mm (the ladder). 0.842 mm (0.387 / 0.748),
  // 2.02x, 2.97x, before the matched points slid to where the scans' texture matches the reference's
  // (texture_slide.h); 0.850 mm (2.04x) before
  // the matched points slid towards where the scans face the expected way (normal_slide.h); 0.858 mm (2.06x)
  // before the lines from the markers' gradients and the normal agreement test (normal_transfer.h); 0.880 mm
  // (2.12x) with the lip band 10 mm wide instead of 0.26 of the mouth's width (NormalTransferOptions); 0.894
  // mm (0.413 / 0.793) before the second pass looked for the skin past the solved region
  // (first_model_entries.h); 1.066 mm (0.495 / 0.944), 3.75x, before the extension past the solved region
  // (densify.h: the 263 moving vertices outside it, most on the jaw line below the ear, were 2.31 mm off,
  // then 0.83 mm, now 0.59 mm); 1.083 mm before the lip band's second pass (first_model_entries.h); 1.107 mm
  // (0.970 sliding), 3.90x, before the matched points went onto the scans' tangent planes (normal_transfer.h:
  // onto_hit_plane). Before the scans' α and sparse meshes came from the painted dots
  // (marker_dot_fit.h): 1.579 mm (0.727 / 1.402), floor 0.389 mm, 4.06x; 4.41x while the lip band cast
  // rays, 4.74x before the band and the extrapolated coverage edge. The printed ladder now: with true points
  // at the entries 0.521, every entry present 0.511, and no mode prior 0.286 (the floor). So what is left is
  // the entries' own error (0.89 mm from their true places, 99 % present); before the extension and the
  // second pass the entries missing weighed as much (0.812 → 0.518 mm).
  CHECK(c.moving > 1000);
  CHECK(c.rms_mm <= 0.68);
  CHECK(c.transfer_ratio() <= 1.62);
  CHECK(c.ratio() <= 2.38);
  // Leave-one-viseme-out (issue 13's held-out form): 0.738 mm (0.740 before the uncorrelated entries were
  // left out, 0.897 before the texture slide, 0.903 before
  // the normal slide) over the 86 % of the moving entries that the
  // held-out models solved (they carry nothing past their solved region; 0.921 over 92 % before the normal
  // agreement test, which leaves more vertices to the second pass; 0.947 with the 10 mm band).
  CHECK(c.held_out_rms_mm >= c.rms_mm);
  CHECK(c.held_out_rms_mm <= 0.78);
  CHECK(c.held_out_entries >= 0.8 * c.moving * static_cast<double>(s.build.visemes.size()));
}

// The model's face at each viseme's α, its triangles folded against the mean (folded_triangles.h), summed
// over the visemes; and the RMS over `rows` of every viseme rebuilt through `dense` against the truth.
long folds_over_visemes(const Sample& s, const DensifyResult& dense) {
  long n = 0;
  const Eigen::MatrixXd alpha = visemes_alpha(s);
  for (Eigen::Index i = 0; i < alpha.rows(); ++i)
    for (std::uint8_t f : folded_triangle_mask(dense.mean, s.build.model.mean.triangles, dense.modes,
                                               alpha.row(i).transpose()))
      n += f;
  return n;
}

double rms_over_visemes(const Sample& s, const DensifyResult& dense,
                        const std::vector<Eigen::MatrixX3d>& truth, const std::vector<int>& rows) {
  double sum = 0;
  for (size_t i = 0; i < truth.size(); ++i)
    sum += std::pow(rms_over(dense_shape(dense, s.build.visemes[i].fit.alpha), truth[i], rows), 2);
  return std::sqrt(sum / static_cast<double>(truth.size()));
}

// The RMS angle (degrees) between each triangle's normal on `shape` and on the truth, over the triangles
// whose corners all lie in `rows` (what a viewer sees of the surface's shape: its shading).
double normal_error_deg(const Eigen::MatrixX3d& shape, const Eigen::MatrixX3d& truth,
                        const RowMatrixX3i& triangles, const std::vector<int>& rows) {
  std::vector<std::uint8_t> in(truth.rows(), 0);
  for (int v : rows) in[v] = 1;
  double sum = 0;
  long n = 0;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    if (!(in[triangles(f, 0)] && in[triangles(f, 1)] && in[triangles(f, 2)])) continue;
    auto normal = [&](const Eigen::MatrixX3d& x) {
      const Eigen::Vector3d a = x.row(triangles(f, 0)), b = x.row(triangles(f, 1)),
                            c = x.row(triangles(f, 2));
      return Eigen::Vector3d((b - a).cross(c - a));
    };
    const Eigen::Vector3d t = normal(truth), m = normal(shape);
    if (t.norm() == 0 || m.norm() == 0) continue;
    const double angle = std::acos(std::clamp(t.normalized().dot(m.normalized()), -1.0, 1.0)) * 180 / M_PI;
    sum += angle * angle;
    ++n;
  }
  return n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

double normal_error_over_visemes(const Sample& s, const DensifyResult& dense,
                                 const std::vector<Eigen::MatrixX3d>& truth, const std::vector<int>& rows) {
  double sum = 0;
  for (size_t i = 0; i < truth.size(); ++i)
    sum += std::pow(normal_error_deg(dense_shape(dense, s.build.visemes[i].fit.alpha), truth[i],
                                     s.build.model.mean.triangles, rows),
                    2);
  return std::sqrt(sum / static_cast<double>(truth.size()));
}

TEST_CASE("sample dataset: the folds smoothed away, the shading and the lip corners nearer the truth") {
  // The final densification again with its mean and modes as eq. 3 solves them (unfold.h off), against
  // the model as built. Measured: 2309 -> 351 folds over the 15 visemes (the truth's own places fold 213);
  // the mean's creased triangles 195 -> 7 (`densehead demo`'s model: 282 -> 5); the triangles' normals
  // against the truth's over the moving region 22.7 -> 13.7 degrees RMS, at the lip corners (the vertices
  // within 8 mm of the rim's ends) 55.2 -> 28.8 degrees (the reference scan's own noise tangles its smallest
  // triangles there); the moving region 0.635 -> 0.631 mm, the lip corners 0.696 -> 0.650 mm, the rim at /m/
  // 0.676 -> 0.625 mm. (A build without it anywhere: 2254 folds, normals 26.3 and 65.5 degrees, 0.643,
  // 0.744 and 0.676 mm.) The rendered /f/ and /a/ lost their dark specks at the lips (the backs of folded
  // triangles).
  const Sample& s = sample();
  const std::vector<Eigen::MatrixX3d> truth = true_viseme_locations(s);
  DensifyOptions raw_options = s.build.densify_options;
  raw_options.unfold.rounds = 0;
  const DensifyResult raw = densify(s.build.matched, visemes_alpha(s), s.build.reference_head,
                                    s.build.model.mean.triangles, raw_options);
  const DensifyResult& built = s.build.dense;
  REQUIRE(built.unfold.rounds > 0);
  const std::vector<int> moving = moving_vertices(truth), rim = mouth_rim_vertices(s);
  const int ref = s.build.reference;
  int left = rim.front(), right = rim.front();  // the rim's ends along the model's x (across the face)
  for (int v : rim) {
    if (truth[ref](v, 0) < truth[ref](left, 0)) left = v;
    if (truth[ref](v, 0) > truth[ref](right, 0)) right = v;
  }
  std::vector<int> corners;
  for (Eigen::Index v = 0; v < truth[ref].rows(); ++v)
    if (std::min((truth[ref].row(v) - truth[ref].row(left)).norm(),
                 (truth[ref].row(v) - truth[ref].row(right)).norm()) < 8)
      corners.push_back(static_cast<int>(v));
  const int m = viseme_index(s, "m");
  const long folds_raw = folds_over_visemes(s, raw), folds_built = folds_over_visemes(s, built);
  const double moving_raw = rms_over_visemes(s, raw, truth, moving),
               moving_built = rms_over_visemes(s, built, truth, moving);
  const double corners_raw = rms_over_visemes(s, raw, truth, corners),
               corners_built = rms_over_visemes(s, built, truth, corners);
  const double rim_raw = rms_over(dense_shape(raw, s.build.visemes[m].fit.alpha), truth[m], rim);
  const double rim_built = rms_over(dense_shape(built, s.build.visemes[m].fit.alpha), truth[m], rim);
  const double normals_raw = normal_error_over_visemes(s, raw, truth, moving);
  const double normals_built = normal_error_over_visemes(s, built, truth, moving);
  const double corner_normals_raw = normal_error_over_visemes(s, raw, truth, corners);
  const double corner_normals_built = normal_error_over_visemes(s, built, truth, corners);
  std::printf(
      "unfolded (as eq. 3 solves them -> as built): folds over the visemes %ld -> %ld (the solved face "
      "before the extension: %ld -> %ld in %d rounds, %s); the mean's creased triangles %ld -> %ld; normals "
      "against the truth's, moving region %.1f -> %.1f deg, lip corners %.1f -> %.1f deg; moving region "
      "%.3f -> %.3f mm; lip corners (%zu vertices) %.3f -> %.3f mm; rim at /m/ %.3f -> %.3f mm\n",
      folds_raw, folds_built, built.unfold.folded_before, built.unfold.folded_after, built.unfold.rounds,
      built.unfold.stop_reason.c_str(), built.unfold_mean.folded_before, built.unfold_mean.folded_after,
      normals_raw, normals_built, corner_normals_raw, corner_normals_built, moving_raw, moving_built,
      corners.size(), corners_raw, corners_built, rim_raw, rim_built);
  CHECK(folds_built <= folds_raw / 5);
  CHECK(built.unfold_mean.folded_after <= built.unfold_mean.folded_before / 10);
  CHECK(normals_built <= 2.0 / 3.0 * normals_raw);
  CHECK(corner_normals_built <= 2.0 / 3.0 * corner_normals_raw);
  CHECK(built.unfold.folded_after < built.unfold.folded_before);
  CHECK(moving_built <= moving_raw);
  CHECK(corners_built <= corners_raw);
  CHECK(rim_built <= rim_raw);
}

// `build --truth` reads the truth from the dataset's files (synth/build_truth.h) and finds its own frame; the
// tests take it from the dataset in memory. Both must give the same places and perfect-transfer points.
TEST_CASE("sample dataset: the truth that build --truth reads from the written dataset is the tests' own") {
  const Sample& s = sample();
  const std::filesystem::path dir = std::filesystem::path(DENSEHEAD_TEST_OUTPUT_DIR) / "sample_truth";
  std::filesystem::remove_all(dir);
  write_sample_truth(dir, s.data);
  std::vector<LabelledScan> scans;
  for (const auto& sc : s.data.scans) scans.push_back({sc.label, sc.label + ".ply", sc.mesh});
  const BuildTruth read = build_truth(s.build, scans, load_sample_truth(dir));
  const auto places = true_viseme_locations(s);
  long missing = 0;
  const auto perfect = perfect_transfer_points(s, places, &missing);
  REQUIRE(read.visemes.size() == places.size());
  double worst_place = 0, worst_point = 0;
  for (size_t i = 0; i < places.size(); ++i) {
    CHECK(read.visemes[i].label == s.build.visemes[i].label);
    worst_place = std::max(worst_place, (read.visemes[i].places - places[i]).rowwise().norm().maxCoeff());
    worst_point = std::max(worst_point, (read.visemes[i].scan_points - perfect[i]).rowwise().norm().maxCoeff());
  }
  std::printf("truth read back: places within %.2g mm, perfect-transfer points within %.2g mm of the tests' own; "
              "%ld off the scans (%ld); frame fit %.3f mm RMS\n", worst_place, worst_point, read.off_the_scans, missing,
              read.frame_fit_rms_mm);
  CHECK(worst_place < 1e-3);
  CHECK(worst_point < 1e-3);
  CHECK(read.off_the_scans == missing);
  CHECK(read.frame_fit_rms_mm < 0.1);
  // Another dataset's truth (another seed: other scans) is refused.
  SynthOptions other = synth_options("apfel", true, 240);
  other.seed = 2;
  const std::filesystem::path other_dir = dir / "other";
  write_sample_truth(other_dir, synthesize_sample(other));
  CHECK_THROWS_WITH_AS(build_truth(s.build, scans, load_sample_truth(other_dir)), doctest::Contains("not this dataset"),
                       Error);
}

TEST_CASE("sample dataset: leave-one-viseme-out errors") {
  const Sample& s = sample();
  std::vector<double> med, p95;
  for (const auto& v : s.build.visemes) {
    std::printf("  held out %-7s median %.3f mm, p95 %.3f mm\n", v.label.c_str(), v.loo_median, v.loo_p95);
    med.push_back(v.loo_median), p95.push_back(v.loo_p95);
    CHECK(v.loo_median >= 0);
  }
  std::printf("leave-one-viseme-out (sample): median of medians %.3f mm, median p95 %.3f mm\n", pct(med, 0.5),
              pct(p95, 0.5));
  CHECK(pct(med, 0.5) < 1.0);
}

namespace {

// Per-frame sparse coefficients of a new capture, as `densehead` gets them for any sequence: each frame's
// visible rigid markers fitted onto the model's rigid reference (Umeyama, no scale; the head-motion step
// of the sparse stage), then α by least squares over the frame's observed markers (the E-step of the PCA
// with missing data, eq. 2, with the model's mean and modes fixed). Frames with fewer than 3 rigid markers
// or fewer observed coordinates than q get no α (skipped).
struct FrameCoefficients {
  std::vector<int> frames;
  std::vector<Eigen::VectorXd> alpha;
};

FrameCoefficients project_sequence(const SparseModel& m, const MarkerSequence& seq, int stride) {
  const int q = m.mode_count();
  std::vector<int> model_marker(seq.marker_count(), -1);
  for (int i = 0; i < m.marker_count(); ++i)
    for (int c = 0; c < seq.marker_count(); ++c)
      if (seq.labels[c] == m.labels[i]) model_marker[c] = i;
  std::vector<int> rigid_slot(m.marker_count(), -1);
  for (size_t k = 0; k < m.rigid_markers.size(); ++k) rigid_slot[m.rigid_markers[k]] = static_cast<int>(k);
  FrameCoefficients out;
  for (int t = 0; t < seq.frame_count(); t += stride) {
    std::vector<std::pair<int, int>> vis;  // (rigid slot, sequence marker)
    for (int c = 0; c < seq.marker_count(); ++c)
      if (model_marker[c] >= 0 && rigid_slot[model_marker[c]] >= 0 && seq.is_observed(t, c))
        vis.emplace_back(rigid_slot[model_marker[c]], c);
    if (vis.size() < 3) continue;
    Eigen::Matrix3Xd src(3, vis.size()), dst(3, vis.size());
    for (size_t a = 0; a < vis.size(); ++a) {
      src.col(a) = seq.position(t, vis[a].second).cast<double>();
      dst.col(a) = m.rigid_reference.row(vis[a].first).transpose();
    }
    const Eigen::Matrix4d A = rigid_procrustes(src, dst);
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(q, q);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(q);
    int coordinates = 0;
    for (int c = 0; c < seq.marker_count(); ++c) {
      const int i = model_marker[c];
      if (i < 0 || !seq.is_observed(t, c)) continue;
      const Eigen::Vector3d x =
          A.topLeftCorner<3, 3>() * seq.position(t, c).cast<double>() + A.topRightCorner<3, 1>();
      const Eigen::MatrixXd U = m.modes.middleRows<3>(3 * i);
      N += U.transpose() * U;
      b += U.transpose() * (x - m.mean.segment<3>(3 * i));
      coordinates += 3;
    }
    if (coordinates < q) continue;
    out.frames.push_back(t);
    out.alpha.push_back(N.ldlt().solve(b));
  }
  return out;
}

// RMS (mm, per vertex) of the best rank-q affine fit of the rows of D (F × 3n): the oracle dense PCA.
// Gram matrix C Cᵀ (rows × rows), lower triangle only: what symmetric_eigen reads, at half the cost.
Eigen::MatrixXd gram_lower(const Eigen::MatrixXd& C) {
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(C.rows(), C.rows());
  G.selfadjointView<Eigen::Lower>().rankUpdate(C);
  return G;
}

double pca_residual_rms(const Eigen::MatrixXd& D, int q) {
  const Eigen::MatrixXd C = D.rowwise() - D.colwise().mean();
  const Eigen::Index F = D.rows();
  const double per_vertex = static_cast<double>(F) * static_cast<double>(D.cols() / 3);
  if (q == 0) return std::sqrt(C.squaredNorm() / per_vertex);
  const Eigen::VectorXd eigenvalues = symmetric_eigen(gram_lower(C), false).values;  // F, ascending
  const double residual = eigenvalues.head(std::max<Eigen::Index>(0, F - q)).sum();
  return std::sqrt(std::max(0.0, residual) / per_vertex);
}

// True dense frames (F × 3n, model frame) of `data` at the given frames: covered model vertex v is the
// reference scan vertex's true surface location (ICT triangle + barycentrics) on the frame's deformed face.
Eigen::MatrixXd true_dense_frames(const Sample& s, const SampleDataset& data, const std::vector<int>& frames,
                                  const std::vector<int>& covered) {
  Eigen::MatrixXd D(frames.size(), 3 * covered.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    const auto w = data.track.weights.row(frames[f]);
    const RowMatrixX3f X = data.face.deformed(std::span<const float>(w.data(), w.size()));
    for (size_t k = 0; k < covered.size(); ++k)
      D.block<1, 3>(f, 3 * k) = model_frame_location(s, data.face, X, covered[k]).transpose();
  }
  return D;
}

// RMS (mm, per vertex) of the rows of E (F × 3n).
double rms_per_vertex(const Eigen::MatrixXd& E) {
  return std::sqrt(E.squaredNorm() / (static_cast<double>(E.rows()) * (E.cols() / 3)));
}

// RMS error of a dense model on the frames: prediction mean + modes·α_f at the covered vertices vs truth.
double dense_model_rms(const DensifyResult& model, const std::vector<Eigen::VectorXd>& alpha,
                       const std::vector<int>& covered, const Eigen::MatrixXd& truth) {
  double sum = 0;
  for (size_t f = 0; f < alpha.size(); ++f) {
    const Eigen::MatrixX3d full = dense_shape(model, alpha[f]);
    for (size_t k = 0; k < covered.size(); ++k)
      sum += (full.row(covered[k]) - truth.block<1, 3>(f, 3 * k)).squaredNorm();
  }
  return std::sqrt(sum / (static_cast<double>(alpha.size()) * covered.size()));
}

}  // namespace

// The held-out sequence: the other bundled capture (`facial`), its own head motion, noise and occlusion,
// never seen by the build. Truth per frame: each covered model vertex's true surface location (the
// reference scan vertex's ICT triangle + barycentrics) on the frame's deformed ICT face, mapped into the
// model frame (G_R, G_t). Prediction: the dense model at the frame's α (project_sequence). Oracle: a dense
// PCA with the same q fitted to the true dense frames themselves (the best any q-mode linear model of
// these vertices can do on this sequence, with perfect data and per-frame optimal coefficients).
// Lip vertices (published set): covered model vertices whose true location on the neutral face lies
// within 6 mm of an ICT lip landmark (iBUG-68 points 48–67: outer contour and the four inner points).
TEST_CASE("sample dataset: whole sequence from the other capture vs an oracle dense PCA") {
  const Sample& s = sample();
  const SampleDataset test = synthesize_sample(synth_options("facial", false, 1200));
  const SparseModel& m = s.build.sparse.model;
  const DensifyResult& dense = s.build.dense;
  const auto& rscan = s.data.scans[s.build.reference];
  const int q = m.mode_count();
  std::vector<int> covered;
  for (size_t v = 0; v < dense.solved.size(); ++v)
    if (dense.solved[v]) covered.push_back(static_cast<int>(v));
  const auto& lm = ict_lip_landmarks();
  std::vector<int> lip_landmarks = lm.upper_outer;
  lip_landmarks.insert(lip_landmarks.end(), lm.lower_outer.begin(), lm.lower_outer.end());
  for (int v : {lm.inner_corner_left, lm.inner_corner_right, lm.inner_upper_mid, lm.inner_lower_mid})
    lip_landmarks.push_back(v);
  std::vector<int> lip_index;  // into covered
  for (size_t k = 0; k < covered.size(); ++k) {
    const int v = covered[k];
    const Eigen::Vector3d p = location(s.data.face, s.data.face.neutral, rscan.location_triangles[v],
                                       rscan.location_barycentrics.row(v).transpose());
    for (int l : lip_landmarks)
      if ((p - s.data.face.neutral.row(l).cast<double>().transpose()).norm() < 6.0) {
        lip_index.push_back(static_cast<int>(k));
        break;
      }
  }
  const FrameCoefficients fc = project_sequence(m, test.markers, 4);
  const int F = static_cast<int>(fc.frames.size()), n = static_cast<int>(covered.size());
  REQUIRE(F > 50);
  REQUIRE(n > 1000);
  const Eigen::MatrixXd truth = true_dense_frames(s, test, fc.frames, covered);
  Eigen::MatrixXd pred(F, 3 * n);
  for (int f = 0; f < F; ++f) {
    const Eigen::MatrixX3d full = dense_shape(dense, fc.alpha[f]);
    for (int k = 0; k < n; ++k) pred.block<1, 3>(f, 3 * k) = full.row(covered[k]);
  }
  double sum = 0, lip_max_sum = 0;
  std::vector<double> vertex_rms(n, 0.0);
  for (int f = 0; f < F; ++f) {
    double mx = 0;
    for (int k = 0; k < n; ++k) {
      const double e2 = (pred.block<1, 3>(f, 3 * k) - truth.block<1, 3>(f, 3 * k)).squaredNorm();
      sum += e2;
      vertex_rms[k] += e2 / F;
    }
    for (int k : lip_index) mx = std::max(mx, (pred.block<1, 3>(f, 3 * k) - truth.block<1, 3>(f, 3 * k)).norm());
    lip_max_sum += mx;
  }
  const double rms = std::sqrt(sum / (static_cast<double>(F) * n));
  const double oracle = pca_residual_rms(truth, q);
  // Context for the ratio: how much the covered vertices move on this sequence (RMS about their mean
  // position), and the error of the model's dense mean alone (α = 0).
  const double motion = pca_residual_rms(truth, 0);
  double mean_only = 0;
  {
    const Eigen::MatrixX3d mu = dense_shape(dense, Eigen::VectorXd::Zero(q));
    for (int f = 0; f < F; ++f)
      for (int k = 0; k < n; ++k) mean_only += (mu.row(covered[k]) - truth.block<1, 3>(f, 3 * k)).squaredNorm();
    mean_only = std::sqrt(mean_only / (static_cast<double>(F) * n));
  }
  for (double& v : vertex_rms) v = std::sqrt(v);
  const double ratio = rms / oracle;
  std::printf("whole sequence (facial, %d frames, %d covered vertices): RMS %.3f mm, oracle (dense PCA q=%d) %.3f mm, "
              "ratio %.2f\n", F, n, rms, q, oracle, ratio);
  std::printf("  motion of the covered vertices (RMS about their mean) %.3f mm; dense mean alone %.3f mm; per-vertex "
              "RMS median %.3f, p99 %.3f, max %.3f mm\n",
              motion, mean_only, pct(vertex_rms, 0.5), pct(vertex_rms, 0.99), pct(vertex_rms, 1.0));
  std::printf("  lip vertices (%zu: true location within 6 mm of an ICT lip landmark 48-67): mean per-frame max error "
              "%.3f mm\n", lip_index.size(), lip_max_sum / F);

  // Where the gap to the oracle comes from: a ladder of better-informed models, each removing one source
  // of error, all evaluated on the same frames with the same q.
  //  a. training oracle: a dense PCA fitted to the true dense frames of the TRAINING capture (apfel),
  //     each test frame projected onto it (optimal coefficients, no markers): the best any q-mode model
  //     learnt from that speech can do on the held-out sequence.
  //  b. perfect-data densification: eq. 3 solved with the training capture's true dense frames instead of
  //     15 scans (dense mean and modes by least squares on the sparse stage's own α of those frames),
  //     driven by the test frames' α from their markers: the floor of any dense model driven by these α.
  //  c. perfect transfer: our densification with every matched point replaced by its true location (α as
  //     fitted), and (d) also with each viseme's α replaced by its truth's coefficients in (b).
  std::vector<int> training_frames;
  std::vector<Eigen::VectorXd> training_alpha;
  for (size_t r = 0; r < s.build.sparse.pca_frames.size(); r += 8) {
    training_frames.push_back(s.build.sparse.pca_frames[r]);
    training_alpha.push_back(s.build.sparse.pca.coefficients.row(r).transpose());
  }
  const Eigen::MatrixXd training_truth = true_dense_frames(s, s.data, training_frames, covered);
  double training_oracle = 0;
  {
    const Eigen::RowVectorXd mu = training_truth.colwise().mean();
    const Eigen::MatrixXd C = training_truth.rowwise() - mu;
    const SymmetricEigen eig = symmetric_eigen(gram_lower(C));     // ascending
    Eigen::MatrixXd V = C.transpose() * eig.vectors.rightCols(q);  // 3n × q principal directions
    for (int c = 0; c < q; ++c) V.col(c).normalize();
    const Eigen::MatrixXd E = truth.rowwise() - mu;
    training_oracle = rms_per_vertex(E - E * V * V.transpose());
  }
  const int T = static_cast<int>(training_frames.size());
  Eigen::MatrixXd design(T, q + 1), test_design(F, q + 1);
  for (int f = 0; f < T; ++f) design.row(f) << 1, training_alpha[f].transpose();
  for (int f = 0; f < F; ++f) test_design.row(f) << 1, fc.alpha[f].transpose();
  // Normal equations of a (q+1)-column design (well conditioned; LDLT is already instantiated here).
  const Eigen::MatrixXd perfect = (design.transpose() * design).ldlt().solve(design.transpose() * training_truth);
  // perfect: (q+1) × 3n, row 0 the dense mean, rows 1..q the dense modes
  const double perfect_data = rms_per_vertex(truth - test_design * perfect);
  MatchedVisemes true_matches = s.build.matched;
  for (size_t j = 0; j < true_matches.positions.size(); ++j) {
    const RowMatrixX3f X = s.data.face.deformed(s.data.scans[j].weights);
    for (size_t v = 0; v < true_matches.coordinates.size(); ++v) {
      if (true_matches.coordinates[v].facet < 0) continue;
      true_matches.present[j][v] = 1;
      true_matches.positions[j].row(v) = model_frame_location(s, s.data.face, X, static_cast<int>(v)).transpose();
    }
  }
  const RowMatrixX3i& reference_triangles = s.build.model.mean.triangles;
  const DensifyResult with_true_matches = densify(true_matches, dense.beta, s.build.reference_head,
                                                  reference_triangles, s.build.densify_options);
  const double perfect_transfer = dense_model_rms(with_true_matches, fc.alpha, covered, truth);
  Eigen::MatrixXd true_viseme_alpha(dense.beta.rows(), q);
  {
    const Eigen::MatrixXd modes = perfect.bottomRows(q).transpose();  // 3n × q
    const auto solver = (modes.transpose() * modes).ldlt();
    for (Eigen::Index j = 0; j < true_viseme_alpha.rows(); ++j) {
      Eigen::VectorXd y(3 * n);
      for (int k = 0; k < n; ++k) y.segment<3>(3 * k) = true_matches.positions[j].row(covered[k]).transpose();
      true_viseme_alpha.row(j) = solver.solve(modes.transpose() * (y - perfect.row(0).transpose())).transpose();
    }
  }
  const double perfect_transfer_and_alpha =
      dense_model_rms(densify(true_matches, true_viseme_alpha, s.build.reference_head, reference_triangles,
                              s.build.densify_options),
                      fc.alpha, covered, truth);
  std::printf("  error ladder (RMS, mm): ours %.3f | with true matched points %.3f | and true viseme alpha %.3f | "
              "perfect-data densification (training truth frames) %.3f | training oracle %.4f | oracle %.4f\n",
              rms, perfect_transfer, perfect_transfer_and_alpha, perfect_data, training_oracle, oracle);
  // The ladder must be a ladder (each model better informed than the one before), and (b) is the floor
  // that the 2x of the in-sample oracle cannot reach with 0.2 mm marker noise.
  CHECK(perfect_transfer < rms);
  CHECK(perfect_transfer_and_alpha < perfect_transfer);
  CHECK(perfect_data < perfect_transfer_and_alpha);
  CHECK(training_oracle < perfect_data);
  CHECK(oracle <= training_oracle);
  CHECK(perfect_data > 2 * oracle);
  // Bounds reached today (RMS 1.15 mm, ratio 121, lip error 5.6 mm), so a regression fails. The issue's
  // target (within 1.5x, at worst 2x, of the oracle) is NOT met, and the ladder shows why: the in-sample
  // oracle (0.010 mm) is a rank-q fit to noise-free truth, while even perfect dense data driven by the α of
  // 0.2 mm-noise markers stay near 0.18 mm (19x); the 15 sustained visemes (5-20 σ from the speech mean)
  // with their true matched points and true α give 0.46 mm; fitted α 0.72 mm; the transfer's matched-point
  // errors (median 0.6-1.0 mm) take it to 1.15 mm. Random scan noise explains about a quarter of that last
  // step (0.3 mm added to the true points gives 0.84 mm); the rest is systematic, and transferring from the
  // visemes' true marker positions does not remove it (tried: 1.04-1.28 mm).
  // Today: RMS 0.447 mm over 10345 covered vertices, ratio 68 (0.450 over 10383 before the entries whose
  // texture correlated nowhere were left out, 0.606 over 10375 before the texture slide,
  // texture_slide.h; 0.608 over 10373 before the slide towards the
  // scans' expected normals, 0.644 over 10379 before the lines from the
  // markers' gradients and the normal agreement test; 0.640 with the 10 mm lip band; 0.738 over 5713 before
  // the second pass solved the skin past the markers, 0.748 before the lip band's second pass, 0.873 before
  // the matched points went onto the scans' tangent planes, 1.006 before the painted dots; the ratio was 97).
  CHECK(rms < 0.48);
  CHECK(ratio < 75);
  // Issue 13's target, the lip error at least halved (5.6 mm when it was filed, 5.53 before the lip band
  // followed the rim): 1.846 mm (1.884 before the entries whose texture correlated nowhere were left out,
  // 1.967 if the inner lip's were too; 1.994 before the texture slide, texture_slide.h; 2.001 before the
  // slide towards the scans' expected normals; with every slide step crossing the scan again 2.015, 2.07 with
  // the lip band's entries slid too, 2.14 with that and without the densification's residual test; 2.04
  // before the normal agreement test; since the band is 0.26 of the mouth's width, 11.8 mm: 2.14 at 10
  // mm, 2.12 before the lip band's second pass, 2.18 before the tangent planes, 2.72 before the painted
  // dots; 2.77 with the membrane fill of the band alone, 2.97 with the thin plate alone).
  CHECK(lip_max_sum / F <= 1.92);
}

// The coverage border (densify.h): past the solved vertices the displacement is extended by the screened
// Laplace equation, decaying over DensifyOptions::extension_length_mm. A seam or tear shows as a jump of the
// displacement between the two ends of an edge, i.e. a large displacement gradient (jump / edge length, mm
// per mm). Each mode at 3σ: the largest gradient over edges that touch an unsolved vertex should stay well
// within the largest over the solved face's own edges (where the motion is what the data say). Every
// unsolved vertex obeys the maximum principle (|mode| ≤ weight × the largest over the solved vertices,
// coordinate by coordinate), and the weight decays with the surface distance from the solved region. Checked
// on the first densification (the transfer's entries alone), whose extension reaches far: the second pass
// (first_model_entries.h) solves all but a few of those vertices from the scans.
TEST_CASE("sample dataset: the dense modes carry on smoothly past the solved region and decay away from it") {
  const Sample& s = sample();
  MatchedVisemes transferred = s.build.matched;
  transferred.present = s.build.transferred;
  const DensifyResult dense = densify(transferred, visemes_alpha(s), s.build.reference_head,
                                      s.build.model.mean.triangles, s.build.densify_options);
  std::printf("the final model: %d solved vertices, %ld not\n", s.build.dense.solved_count,
              static_cast<long>(s.build.dense.weight.size()) - s.build.dense.solved_count);
  CHECK(s.build.dense.solved_count > dense.solved_count);
  const RowMatrixX3i& tris = s.build.model.mean.triangles;
  const Eigen::Index V = dense.weight.size();
  std::vector<int> solved;
  for (Eigen::Index v = 0; v < V; ++v)
    if (dense.solved[v]) solved.push_back(static_cast<int>(v));
  const double l = s.build.densify_options.extension_length_mm;
  const std::vector<double> distance = surface_distance(s.build.reference_head, tris, solved, 10 * l);
  // The weight against the surface distance: the largest in each band of one decay length. It decays a little
  // slower than e^(−s/ℓ) (a strip's: harmonic_extension.h): the edges' path is longer than the surface's,
  // and the unsolved skin lies in strips beside the mesh's border.
  std::vector<double> largest(4, 0.0);
  std::vector<int> count(4, 0);
  for (Eigen::Index v = 0; v < V; ++v) {
    if (dense.solved[v]) continue;
    const int band = std::min(3, static_cast<int>(distance[v] / l));
    largest[band] = std::max(largest[band], dense.weight[v]);
    ++count[band];
  }
  std::printf("past the solved region (%d solved vertices, %ld not; decay length %.0f mm): largest weight at a "
              "surface distance of 0-1, 1-2, 2-3, 3+ decay lengths: %.3f %.3f %.3f %.3f (%d, %d, %d, %d vertices)\n",
              dense.solved_count, static_cast<long>(V) - dense.solved_count, l, largest[0], largest[1], largest[2],
              largest[3], count[0], count[1], count[2], count[3]);
  CHECK(count[2] + count[3] > 100);
  // Each decay length costs the weight a factor: e^−1 = 0.37 for a strip's extension, a little less here
  // (measured 0.62, 0.43, 0.46 band to band); an extension that did not decay would keep about 1.
  for (int band = 1; band < 4; ++band) CHECK(largest[band] <= 0.75 * largest[band - 1]);
  check_smooth_past_solved(s, dense, "first model");
  check_smooth_past_solved(s, s.build.dense, "final model");
}
