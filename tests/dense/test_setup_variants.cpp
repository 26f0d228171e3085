// ctest: one-process, release-only
// Issue 13's harder set-ups, each through the whole pipeline (synth → build) and measured against its own
// truth, so nothing is tuned to the bundled sample's: a fast-moving head (the synthesized head motion 4x
// faster and twice as large), and the face scaled by 0.8, 1.1 and 1.2 (another head size: every threshold in
// mm meets other distances). Per set-up: the sparse modes' unexplained variance of the true marker motion
// against the oracle's (PCA of the noise-free truth, same q), the transfer's hit rates, the lips at /m/
// (the /a/ opening left, the rim against its floors) and the dense error at the same physical points over
// the moving region, against its floors: the perfect-transfer floor (eq. 3 from the points a perfect
// transfer would match on the scans as they are) and the floor from the true places (as if the scans had
// no noise; perfect_transfer_points in built_sample.h says why both).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "dense/correspondence_measures.h"
#include "dense/lip_closure_measures.h"
#include "sparse/oracle_pca.h"

using namespace dh;
using namespace dh::test;

namespace {

struct Variant {
  const char* name;
  double head_speed = 1, head_scale = 1, face_scale = 1;
  bool needs_fallback_fits = false;  // some scans fit only from the wider rotation set (sparse_scan_fit.h)
  double scan_units_per_mm = 1;      // 0.001: the scans in metres, built with the scale fitted (build --scale)
  double moving_rms_mm = 0.68;       // bounds reached on the moving region (mm RMS) …
  double moving_ratio = 2.55;        // … and over its floor from the true places
  double moving_transfer_ratio = 1.70;  // … and over its perfect-transfer floor (issue 13's target: 2x)
};

void check_variant(const Variant& v) {
  SynthOptions o = sample_synth_options("apfel", true, 2400);
  o.head_motion_speed = v.head_speed;
  o.head_motion_scale = v.head_scale;
  o.face_scale = v.face_scale;
  o.scan_units_per_mm = v.scan_units_per_mm;
  BuildOptions build;
  build.fit.estimate_scale = v.scan_units_per_mm != 1;
  const BuiltSample s = build_sample(o, build);
  const double sparse_ratio = ratio_to_oracle(s.data, s.build.sparse, s.build.sparse.model.mode_count());
  double lowest_hit_rate = 1;
  for (size_t j = 0; j < s.build.visemes.size(); ++j) lowest_hit_rate = std::min(lowest_hit_rate, s.build.visemes[j].hit_rate);
  const auto truth = true_viseme_locations(s);
  const std::vector<int> rim = mouth_rim_vertices(s);
  const int m = viseme_index(s, "m");
  REQUIRE(m >= 0);
  const LipClosureReport lips = report_lip_closure(s, truth, rim, s.build.reference, m, v.name);
  int refitted = 0;
  double worst_fit = 0, worst_scale = 0;  // the fitted scale's relative error
  for (const auto& viseme : s.build.visemes) {
    refitted += viseme.fit.coarse_tries > 1;
    worst_fit = std::max(worst_fit, viseme.fit.rms);
    worst_scale = std::max(worst_scale, std::abs(viseme.fit.scale / v.scan_units_per_mm - 1));
  }
  std::printf("%s: %d of %zu scans fitted from a fallback rotation, worst inlier RMS %.3f mm, scale within %.2f %%\n",
              v.name, refitted, s.build.visemes.size(), worst_fit, 100 * worst_scale);
  CHECK((refitted > 0) == v.needs_fallback_fits);
  // The scans' noise measured in the head frame through their true transform (and unit): what synth set.
  CHECK(measure_statistics(s.data).scan_noise_rms_mm == doctest::Approx(o.scan_noise_mm).epsilon(0.05));
  CHECK(worst_scale < 0.002);
  const CorrespondenceMeasures c = report_correspondence(s, truth, v.name);
  std::printf("%s: head motion up to %.1f deg / %.1f mm; sparse unexplained variance %.2fx the oracle's; lowest hit "
              "rate %.1f %%; /m/ open %.1f %%; rim at /m/ %.2f mm (%.2fx the perfect-transfer floor, %.2fx the floor "
              "from the true places); moving region %.3f mm (%.2fx, %.2fx)\n",
              v.name, s.data.head.max_angle_deg, s.data.head.max_translation_mm, sparse_ratio, 100 * lowest_hit_rate,
              100 * lips.m_open, lips.rim.error_rms_mm, lips.rim.error_rms_mm / lips.rim.transfer_floor_rms_mm,
              lips.rim.error_rms_mm / lips.rim.floor_rms_mm, c.rms_mm, c.transfer_ratio(), c.ratio());
  // Bounds reached (figures in the printed line; the bundled sample: 0.643 mm, 1.54x its perfect-transfer
  // floor, /m/ 0 %, rim 0.68 mm). The rim at /m/ is bounded in mm: its floor (eq. 3 with the build's β, from
  // true points) ranges from 0.04 mm (x 1.2) to 0.25 mm since the scans' α come from the painted dots, so its
  // ratio says more about the floor than about the rim (2.5x-18x; 0.9x-2.3x before, with floors of 0.28-0.45
  // mm).
  CHECK(lowest_hit_rate >= 0.9);
  CHECK(lips.m_open <= 0.01);
  CHECK(lips.rim.within_2mm >= 0.98);
  CHECK(lips.rim.error_rms_mm <= 0.85);
  CHECK(lips.rim.error_rms_mm <= 2.0 * lips.rim.transfer_floor_rms_mm);  // issue 17's target: 1.26x-1.54x
  CHECK(c.rms_mm <= v.moving_rms_mm);
  CHECK(c.transfer_ratio() <= v.moving_transfer_ratio);
  CHECK(c.ratio() <= v.moving_ratio);
  CHECK(sparse_ratio <= 6.0);
}

}  // namespace

// Moving region, before / after the scans' α and sparse meshes came from the painted dots (marker_dot_fit.h):
// fast 1.570 / 1.114 mm (4.41x / 4.20x), x 0.8 1.136 / 0.842 mm (2.93x / 4.08x), x 1.1 1.744 / 1.191 mm
// (3.69x / 4.23x), x 1.2 1.907 / 1.543 mm (3.82x / 7.50x), metres 1.575 / 1.079 mm (4.43x / 4.23x). Since the
// matched points go onto the scans' tangent planes (NormalTransferOptions::onto_hit_plane): fast 1.090 mm
// (4.11x), x 0.8 0.834 (4.04x), x 1.1 1.138 (4.04x), x 1.2 1.467 (7.13x), metres 1.061 (4.16x); and with the
// lip band's second pass (first_model_entries.h): 1.073 (4.04x), 0.809 (3.92x), 1.122 (3.98x), 1.458 (7.08x),
// 1.044 mm (4.09x). Since the solved displacement is extended past the solved region rather than faded out
// over 10 mm (densify.h): 0.903 (3.40x), 0.732 (3.54x), 0.933 (3.31x), 1.258 (6.12x), 0.855 mm (3.35x); and
// with the second pass's entries for the skin past the solved region (first_model_entries.h): 0.889 (3.35x),
// 0.725 (3.51x), 0.914 (3.24x), 1.219 (5.92x), 0.840 mm (3.29x); against the perfect-transfer floor (the
// scans as they are) 2.20x, 1.98x, 2.21x, 3.25x, 2.12x. With the lip band 0.26 of the mouth's width rather
// than 10 mm (normal_transfer.h): 0.867 (2.15x; 3.27x), 0.721 (1.97x; 3.49x), 0.891 (2.15x; 3.16x), 1.194
// (3.18x; 5.80x), 0.817 mm (2.07x; 3.20x). The rim at /m/ 1.32x, 1.26x, 1.33x, 1.54x, 1.46x its
// perfect-transfer floor (against the floor from the true places 2.47x, 2.47x, 3.76x, 17.5x, 4.05x: at x 1.2
// that floor is 0.04 mm). With the lines from the markers' gradients and the normal agreement test
// (normal_transfer.h): 0.854 (2.12x; 3.22x), 0.706 (1.93x; 3.42x), 0.870 (2.10x; 3.09x), 1.087 (2.90x;
// 5.28x), 0.804 mm (2.03x; 3.15x); the rim at /m/ as before. With the matched points slid towards where the
// scans face the expected way (normal_slide.h): 0.846 (2.10x; 3.19x), 0.695 (1.90x; 3.37x), 0.852 (2.06x;
// 3.03x), 1.053 (2.81x; 5.12x), 0.795 mm (2.01x; 3.12x); the rim at /m/ as before. With the matched points
// slid to where the scans' texture matches the reference's (texture_slide.h): 0.647 (1.60x; 2.44x), 0.485
// (1.33x; 2.35x), 0.621 (1.50x; 2.20x), 0.797 (2.12x; 3.87x), 0.572 mm (1.45x; 2.24x); the rim at /m/ as
// before (the slide leaves the rim's entries alone). With the entries whose texture correlated nowhere left
// out (texture_slide.h): 0.650 (1.61x; 2.45x), 0.485 (1.33x; 2.35x), 0.622 (1.50x; 2.21x), 0.716 (1.91x;
// 3.48x), 0.570 mm (1.44x; 2.24x).
TEST_CASE("fast head motion (4x faster, twice as large): the whole pipeline against its truth") {
  check_variant({"fast head motion", 4.0, 2.0, 1.0});
}

TEST_CASE("a smaller face (x 0.8): the whole pipeline against its truth") {
  check_variant({"face x 0.8", 1, 1, 0.8, false, 1, 0.51, 2.45, 1.40});
}

TEST_CASE("a larger face (x 1.1): the whole pipeline against its truth") {
  check_variant({"face x 1.1", 1, 1, 1.1});
}

// x 1.2 was refused before the scan fit fell back on the wider rotation set: 5 of 15 scans fitted with the
// pose 13-45 mm off on the rigid markers (inlier RMS 2.5-3.1 mm against the 1 mm limit, on seeds 1-3), so
// `densehead build` stopped and wrote nothing; x 1.15 refused /S/ the same way.
TEST_CASE("a larger face (x 1.2): the whole pipeline against its truth, some scans fitted from a fallback pose") {
  // Its floor from the true places is low (0.206 mm: these β nearly span the truth's motion), hence 3.48x;
  // 1.91x its perfect-transfer floor (0.375 mm): issue 13's 2x, reached since the entries whose texture
  // correlated nowhere are left out (texture_slide.h; 2.12x before, 2.81x before the texture slide). Those
  // entries were 2.1-2.3 mm from their true places, most of them the second pass's guesses for the 807
  // moving vertices that lie past every marker.
  check_variant({"face x 1.2", 1, 1, 1.2, true, 1, 0.75, 3.60, 2.0});
}

// The scans written in metres, built with the scale fitted (`build --scale`). Before the fallback rotations
// this was refused even at the sample's size: with the scale free, the coarse stage ranked scales near 0.62
// of the true one first, and 8 of 15 first fits failed (inlier RMS 2.8-3.7 mm). With the fallback every scan
// fitted, but each at its own scale, up to 1.5 % off (moving region 4.76x its floor). Now the scans are
// fitted at one common scale (build_model.cpp: refit_at_common_scale): 0.02 % off. The rim at /m/ is then
// 0.62 mm, the sample's in mm 0.65 (before the dots; now 0.65 and 0.68 mm).
TEST_CASE("scans in metres, the scale fitted: the whole pipeline against its truth") {
  check_variant({"scans in metres", 1, 1, 1, false, 0.001});
}
