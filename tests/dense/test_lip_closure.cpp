// ctest: one-process, release-only
// Issue 17: the lips close on a set-up unlike the bundled sample's. The "unseen lips" variant (densehead
// synth --lip-markers spread --head-markers 5 --head-placement forehead --weld-lips 1.5): 45 lip markers
// spread over the most moving lip skin at points inside triangles (none on a contour), 5 rigid markers on
// the forehead only, and scans whose touching lips are welded into one surface. Built twice: as `densehead
// build` does it, and with the triangles across the lip gap kept (the issue's build log said "0 lip-gap
// edges left open"), where the rim's affine transfer is worst. Then: does /m/ close (front view of the model
// rebuilt), do the rim vertices reach their true place, against the floor (eq. 3 from perfectly matched
// points, same β), and a ladder that says where what is left comes from.
#include <doctest/doctest.h>

#include <cstdio>
#include <limits>

#include "dense/correspondence_measures.h"
#include "dense/lip_closure_measures.h"

using namespace dh;
using namespace dh::test;

namespace {

SynthOptions unseen_lips_options() {
  SynthOptions o = sample_synth_options("apfel", true, 2400);
  o.layout.lip_placement = LipPlacement::Spread;
  o.layout.head = 5;
  o.layout.head_placement = HeadPlacement::Forehead;
  o.weld_lips_mm = 1.5;
  return o;
}

const BuiltSample& variant() {
  static const BuiltSample s = build_sample(unseen_lips_options());
  return s;
}

const BuiltSample& variant_with_lip_spanning_triangles() {
  static const BuiltSample s = [] {
    BuildOptions o;
    o.triangulation.mouth_strain_threshold = std::numeric_limits<double>::infinity();
    return build_sample(unseen_lips_options(), o);
  }();
  return s;
}

void check_lips_close(const BuiltSample& s, const char* name, double m_open_bound) {
  const auto truth = true_viseme_locations(s);
  const std::vector<int> rim = mouth_rim_vertices(s);
  const int a = s.build.reference, m = viseme_index(s, "m");
  REQUIRE(m >= 0);
  REQUIRE(rim.size() > 20);
  const LipClosureReport r = report_lip_closure(s, truth, rim, a, m, name);
  print_rim_entries(s, truth, rim, m);
  print_rim_ladder(s, truth, rim, m);
  print_floor_openings(s, truth);
  print_opening_with_true_band(s, truth, m);
  int snapped = 0, hidden = 0;
  for (size_t i = 0; i < s.build.matched.rim_snapped.size(); ++i)
    snapped += s.build.matched.rim_snapped[i], hidden += s.build.matched.rim_hidden[i];
  std::printf("  rim transfer: %d entries from the visemes' boundaries, %d left missing (lips closed there)\n", snapped,
              hidden);
  // Before the fix (the rim following the affine facet like any vertex), measured on this variant: rim error
  // at /m/ 4.73 mm RMS (5.2x the floor), 30 % within 2 mm; with the lip-spanning triangles kept 6.28 mm,
  // 14 %, and /m/ 5 % open, neutral 11 %. With the rim entries judged by the outlier tests like any other
  // (74 rim vertices): 1.06 mm (1.17x), 97 %; with the spanning triangles kept 1.06 mm (1.17x), 95 %. Now
  // (not judged, DensifyOptions::test_rim_entries): 1.01 mm (1.12x), 100 %; kept 0.90 mm (0.99x), 100 %.
  // /m/ showed a slit where the floor model shows none: 1.8 % of the /a/ opening (3.6 % with the triangles
  // kept) before the lip band (normal_transfer.h), 1.4 % (2.3 %) while the band cast rays from where the rim
  // said the lips went; the printed swaps put it in the vertices 0-4 mm from the rim, the inner lip. Then the
  // band took no transferred entry and was filled between the rim and the skin beyond it: 0.2 % (1.0 %)
  // counted inside /a/'s box. But the lips meet near the top of that box and the slit lay partly above it:
  // counted with what spills out (mouth_opening.h), the membrane fill left 0.5 % (8.7 %); the membrane and
  // thin-plate fill 0.2 % (8.5 %). With the spanning triangles kept the rim is in place (the ladder) but the
  // band's outer boundary moves with facets across the gap, so the slit stays: not closed.
  CHECK(r.m_open <= m_open_bound);
  // Since the scans' α and sparse meshes come from the painted dots (marker_dot_fit.h): 0.76 mm (1.77x the
  // floor, now 0.43 mm); kept 0.75 mm (1.76x), and /m/ 1 % open there (8.5 % before). Now 0.78 mm (1.84x),
  // kept 0.74 mm (1.75x), /m/ still 1 % open there. Issue 17's target, 2x the perfect-transfer floor (the
  // scans as they are, perfect_transfer_points): 0.78 mm is 1.39x its 0.56 mm; kept 0.74 mm, 1.34x.
  CHECK(r.rim.error_rms_mm <= 0.85);
  CHECK(r.rim.error_rms_mm <= 2.0 * r.rim.transfer_floor_rms_mm);
  CHECK(r.rim.error_rms_mm <= 1.9 * r.rim.floor_rms_mm);
  CHECK(r.rim.within_2mm >= 0.98);
  CHECK(r.worst_open_difference <= 0.12);
}

}  // namespace

TEST_CASE("unseen-lips variant: the set-up is what it says") {
  const BuiltSample& s = variant();
  const MarkerLayout& layout = s.data.layout;
  CHECK(layout.head_markers().size() == 5);
  CHECK(layout.lip_markers().size() == 45);
  for (int i : layout.lip_markers()) {
    // Inside a triangle: on no vertex and no edge.
    CHECK(layout.barycentrics.row(i).minCoeff() > 0.0f);
  }
  for (int i : layout.head_markers()) CHECK(layout.neutral(i, 1) > 40.0f);  // forehead (ICT: eyes at y ~ 30 mm)
  int welded = 0;
  for (const auto& scan : s.data.scans) {
    if (scan.label == "a") CHECK(scan.welded == 0);  // the open mouth stays open
    welded += scan.welded;
  }
  CHECK(welded > 0);
  std::printf("unseen-lips variant: %d markers, %d triangles welding the lips over %zu scans\n", layout.marker_count(),
              welded, s.data.scans.size());
}

TEST_CASE("unseen-lips variant: /m/ closes and the mouth rim reaches its true place") {
  check_lips_close(variant(), "unseen-lips variant", 0.01);  // 0 % (0.2 % before the dots)
}

TEST_CASE("unseen-lips variant with the lip-spanning triangles kept: /m/ closes and the rim reaches its place") {
  const BuiltSample& s = variant_with_lip_spanning_triangles();
  REQUIRE(s.build.triangulation.mouth_edges.empty());
  check_lips_close(s, "unseen-lips variant, lip-spanning triangles kept", 0.02);  // 1 % (8.5 % before the dots)
}

TEST_CASE("unseen-lips variant: dense error at the same physical points over the moving region, against the floor") {
  const CorrespondenceMeasures c = report_correspondence(variant(), true_viseme_locations(variant()), "unseen-lips variant");
  // Issue 13's target is 2x the floor: reached. Measured: 0.663 mm RMS (0.354 along the normal, 0.560
  // sliding), the perfect-transfer floor (the scans as they are) 0.384 mm, 1.72x; the floor from the true
  // places 0.236 mm, 2.80x; worst viseme /f/ 1.21 mm (0.670 mm, 1.74x, 2.83x before the entries whose
  // texture correlated nowhere were left out, texture_slide.h). Before the matched points slid to where the
  // scans' texture matches the reference's (texture_slide.h): 0.914 mm (0.369 / 0.836), 2.38x, 3.87x,
  // /u/ 1.37 mm. Before the matched points slid towards where the scans face the expected way
  // (normal_slide.h): 0.932 mm, 2.42x, 3.95x, /u/ 1.79 mm. Before the lines from the markers' gradients and
  // the normal agreement test (normal_transfer.h; the test alone did most of it): 1.081 mm, 2.81x, 4.57x.
  // With the lip band 10 mm wide instead of 0.26 of the mouth's width: 1.137 mm (0.460 / 1.040), 2.96x, 4.81x
  // (the skin 5-10 mm from the rim 1.95 mm off, now 1.6; the band's fill took after the transfer's entries
  // beyond it, 1.53 mm off); our densification handed a perfect transfer's points 0.556 mm; the entries 1.12
  // mm from their true places, 98 % present. 1.148 mm before the second pass looked for the skin past the
  // solved region (first_model_entries.h). Before the extension past the solved region (densify.h; the 10 mm
  // fall-off): 1.266 mm (0.553 / 1.139), 5.36x; ladder then: true points at the transferred entries 0.789,
  // every entry present 0.529, no prior 0.238; the entries 1.13 mm from their true places, 90 % present (the
  // lip band's from the first model included, first_model_entries.h). Before that second pass: 1.324
  // mm, 5.60x. Before the matched points went onto the scans' tangent planes and the rim snapped to its
  // predicted point (normal_transfer.h): 1.424 mm (1.220 sliding), 6.02x, the entries 1.11 mm off. Before the
  // scans' α and sparse meshes came from the painted dots (marker_dot_fit.h): 1.734 mm, floor 0.519
  // mm, 3.34x: the error fell by a fifth, the floor (eq. 3 with this build's β) by half. 1.852 mm while the
  // band cast rays; before the band and the extrapolated coverage edge: 2.580 mm, 4.97x.
  CHECK(c.moving > 1000);
  CHECK(c.rms_mm <= 0.70);
  CHECK(c.transfer_ratio() <= 1.80);
  CHECK(c.ratio() <= 2.92);
  // Leave-one-viseme-out: 0.754 mm (0.758 before the uncorrelated entries were left out, 0.949 before the
  // texture slide, 0.959 before the normal slide) over the 86 % of the moving entries the held-out models
  // solved (1.121 over 91 % before the normal agreement test, 1.170 with the 10 mm band).
  CHECK(c.held_out_rms_mm >= c.rms_mm);
  CHECK(c.held_out_rms_mm <= 0.80);
}
