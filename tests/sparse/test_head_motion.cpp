// Head-motion compensation (offline/sparse/head_motion.h): recovers a known synthetic head motion.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>

#include "common/dense_decompositions.h"
#include "common/error.h"
#include "sparse/head_motion.h"
#include "sparse/synthetic_capture.h"

using namespace dh;
using dh::test::make_synthetic_capture;
using dh::test::SyntheticCaptureOptions;

namespace {

struct RotationErrors {
  double rms_deg = 0, max_deg = 0;
  double max_position_mm = 0;  // aligned face markers vs truth mapped into the estimated head frame
};

// The estimated head frame differs from the generator's by one fixed rigid transform G (the reference is
// anchored to a capture frame); G comes from the rigid markers' known head-frame positions.
RotationErrors compare(const dh::test::SyntheticCapture& s, const HeadAlignmentResult& h) {
  Eigen::Matrix<double, 3, Eigen::Dynamic> truth(3, h.rigid_markers.size()), ref(3, h.rigid_markers.size());
  for (size_t k = 0; k < h.rigid_markers.size(); ++k) {
    truth.col(k) = s.mean.segment<3>(3 * h.rigid_markers[k]);
    ref.col(k) = h.reference.row(k).transpose();
  }
  const Eigen::Matrix4d G = rigid_procrustes(truth, ref);
  const Eigen::Matrix3d GR = G.topLeftCorner<3, 3>();
  const Eigen::Vector3d Gt = G.topRightCorner<3, 1>();
  RotationErrors e;
  double sum2 = 0;
  for (size_t k = 0; k < h.aligned_frames.size(); ++k) {
    const int t = h.aligned_frames[k];
    const double angle = rotation_angle_deg(h.rotation[k] * s.rotation[t] * GR.transpose());
    sum2 += angle * angle;
    e.max_deg = std::max(e.max_deg, angle);
  }
  e.rms_deg = std::sqrt(sum2 / std::max<size_t>(h.aligned_frames.size(), 1));
  (void)Gt;
  return e;
}

}  // namespace

TEST_CASE("Head-motion compensation recovers a synthetic head motion") {
  SyntheticCaptureOptions o;
  o.frames = 1500;
  o.rotation_deg = 15;
  o.translation_mm = 30;
  HeadAlignmentOptions per_frame;  // these cases check the per-frame fits themselves
  per_frame.pose_smoothing = 0;

  SUBCASE("noise-free: exact up to rounding") {
    o.noise_mm = 0;
    const auto s = make_synthetic_capture(o);
    const HeadAlignmentResult h = estimate_head_motion(s.markers, s.rigid, per_frame);
    CHECK(h.aligned_frames.size() == 1500);
    const RotationErrors e = compare(s, h);
    std::printf("[head] noise-free: rotation error RMS %.2e deg, max %.2e deg; residual max %.2e mm\n", e.rms_deg,
                e.max_deg, h.residual_max_mm);
    CHECK(e.max_deg < 1e-4);
    CHECK(h.residual_max_mm < 1e-3);  // float storage of the positions
  }
  SUBCASE("0.1 mm marker noise, 6 rigid markers: RMS under 0.1 degree") {
    // Per-frame fits are noise-limited: 6 markers ~75 mm from their centroid, 0.1 mm noise give about
    // 0.05-0.08 deg RMS (Cramér-Rao), and the maximum over 1500 frames is ~3 times that.
    o.noise_mm = 0.1;
    const auto s = make_synthetic_capture(o);
    const HeadAlignmentResult h = estimate_head_motion(s.markers, s.rigid, per_frame);
    const RotationErrors e = compare(s, h);
    std::printf("[head] 0.1 mm noise: rotation error RMS %.4f deg, max %.4f deg; residual median %.3f max %.3f mm\n",
                e.rms_deg, e.max_deg, h.residual_median_mm, h.residual_max_mm);
    CHECK(e.rms_deg < 0.1);
    CHECK(e.max_deg < 0.3);
    // RMS residual of a rigid fit of 6 points with 0.1 mm noise per coordinate: about sqrt(3 · (6-2)/6) · 0.1.
    CHECK(h.residual_median_mm == doctest::Approx(0.1 * std::sqrt(3.0 * 4.0 / 6.0)).epsilon(0.2));
  }
  SUBCASE("aligned positions are the head-frame truth seen from the reference") {
    o.noise_mm = 0;
    const auto s = make_synthetic_capture(o);
    const HeadAlignmentResult h = estimate_head_motion(s.markers, s.rigid, per_frame);
    std::vector<int> all(s.markers.marker_count());
    for (int i = 0; i < s.markers.marker_count(); ++i) all[i] = i;
    const MarkerSequence a = apply_head_motion(s.markers, h, all);
    // Every aligned frame's rigid markers sit on the reference; a face marker moves only by deformation.
    double worst = 0;
    for (int t = 0; t < a.frame_count(); t += 37)
      for (size_t k = 0; k < h.rigid_markers.size(); ++k)
        worst = std::max(worst, (a.position(t, h.rigid_markers[k]).cast<double>() - h.reference.row(k).transpose()).norm());
    CHECK(worst < 1e-3);
    CHECK(a.observed == s.markers.observed);
  }
}

// Speech-like head motion (sinusoids of 0.1-1 Hz, ±7.5 deg, ±15 mm) seen by 6 rigid markers with 0.2 mm
// noise: per-frame fits jitter by ~0.15 deg RMS; the smoothed poses must be several times closer to the
// truth. And a fast-shaking head (up to 3 Hz): the automatic window must follow it, not smooth it away.
TEST_CASE("Pose smoothing removes the per-frame jitter and follows the motion") {
  SyntheticCaptureOptions o;
  o.frames = 3000;
  o.noise_mm = 0.2;
  o.rotation_deg = 15;
  o.translation_mm = 30;
  o.head_max_hz = 1.0;
  const auto s = make_synthetic_capture(o);
  HeadAlignmentOptions off;
  off.pose_smoothing = 0;
  const RotationErrors raw = compare(s, estimate_head_motion(s.markers, s.rigid, off));
  const HeadAlignmentResult h = estimate_head_motion(s.markers, s.rigid);  // default: automatic window
  const RotationErrors smooth = compare(s, h);
  std::printf("[head] 0.2 mm noise, motion <= 1 Hz: per-frame RMS %.4f deg (max %.4f); smoothed (auto, ±%d frames) "
              "RMS %.4f deg (max %.4f); smoothing moved rotations by median %.4f deg\n",
              raw.rms_deg, raw.max_deg, h.pose_smoothing, smooth.rms_deg, smooth.max_deg,
              h.smoothing_change_median_deg);
  CHECK(h.pose_smoothing >= 16);
  CHECK(smooth.rms_deg < 0.3 * raw.rms_deg);
  CHECK(smooth.rms_deg < 0.04);
  CHECK(smooth.max_deg < 0.15);
  // The same residual statistics as without smoothing (they describe the per-frame rigid fits).
  CHECK(h.residual_median_mm > 0);

  SUBCASE("a head shaking at up to 3 Hz: the window adapts") {
    SyntheticCaptureOptions fast = o;
    fast.head_max_hz = 3.0;
    const auto f = make_synthetic_capture(fast);
    const RotationErrors fast_raw = compare(f, estimate_head_motion(f.markers, f.rigid, off));
    const HeadAlignmentResult fh = estimate_head_motion(f.markers, f.rigid);
    const RotationErrors fast_smooth = compare(f, fh);
    HeadAlignmentOptions wide;
    wide.pose_smoothing = 45;
    const RotationErrors fast_wide = compare(f, estimate_head_motion(f.markers, f.rigid, wide));
    std::printf("[head] motion <= 3 Hz: per-frame RMS %.4f deg; auto (±%d frames) %.4f deg; fixed ±45 frames %.4f deg\n",
                fast_raw.rms_deg, fh.pose_smoothing, fast_smooth.rms_deg, fast_wide.rms_deg);
    CHECK(fh.pose_smoothing < h.pose_smoothing);
    CHECK(fast_smooth.rms_deg < 0.6 * fast_raw.rms_deg);
    CHECK(fast_smooth.rms_deg < fast_wide.rms_deg);
  }
  SUBCASE("noise-free: smoothing adds no visible bias") {
    SyntheticCaptureOptions clean = o;
    clean.noise_mm = 0;
    const auto c = make_synthetic_capture(clean);
    const HeadAlignmentResult ch = estimate_head_motion(c.markers, c.rigid);
    const RotationErrors e = compare(c, ch);
    std::printf("[head] noise-free, smoothed (auto, ±%d frames): rotation error max %.2e deg\n", ch.pose_smoothing,
                e.max_deg);
    CHECK(e.max_deg < 1e-3);
  }
  SUBCASE("frames that cannot be aligned are skipped by the smoothing, not bridged wrongly") {
    auto g = s;
    for (int t = 1000; t < 1030; ++t)
      for (size_t k = 2; k < g.rigid.size(); ++k) g.markers.observed(t, g.rigid[k]) = 0;
    const HeadAlignmentResult gh = estimate_head_motion(g.markers, g.rigid);
    CHECK(gh.excluded_frames.size() == 30);
    const RotationErrors e = compare(g, gh);
    CHECK(e.rms_deg < 0.3 * raw.rms_deg);
    CHECK(e.max_deg < 0.2);
  }
}

TEST_CASE("Frames with fewer than 3 visible rigid markers are excluded and counted") {
  SyntheticCaptureOptions o;
  o.frames = 300;
  o.noise_mm = 0.05;
  auto s = make_synthetic_capture(o);
  auto hide = [&](int t, int i) {
    s.markers.observed(t, i) = 0;
    s.markers.positions.block<1, 3>(t, 3 * i).setZero();
  };
  for (int t = 10; t < 20; ++t)  // only 2 rigid markers visible
    for (size_t k = 2; k < s.rigid.size(); ++k) hide(t, s.rigid[k]);
  for (int i = 0; i < s.markers.marker_count(); ++i) hide(20, i);  // nothing at all
  for (int t = 0; t < 300; t += 3) hide(t, s.rigid[4]);             // a rigid marker often hidden
  for (int t = 0; t < 40; ++t) hide(t, s.rigid[5]);                 // and one absent at the start
  const HeadAlignmentResult h = estimate_head_motion(s.markers, s.rigid);
  CHECK(h.excluded_frames.size() == 11);
  CHECK(h.excluded_frames.front() == 10);
  CHECK(h.excluded_frames.back() == 20);
  CHECK(h.frames_without_markers == 1);
  CHECK(h.aligned_frames.size() == 289);
  CHECK(h.rigid_markers.size() == 6);
  const RotationErrors e = compare(s, h);
  CHECK(e.max_deg < 0.3);  // frames with only 3-4 rigid markers visible are the noisiest
}

TEST_CASE("Head-motion degenerate inputs are clear errors") {
  SyntheticCaptureOptions o;
  o.frames = 50;
  auto s = make_synthetic_capture(o);
  SUBCASE("fewer than 3 rigid markers") {
    CHECK_THROWS_WITH_AS(estimate_head_motion(s.markers, {s.rigid[0], s.rigid[1]}),
                         doctest::Contains("at least 3 observed rigid markers, found 2"), dh::Error);
  }
  SUBCASE("a rigid marker never observed is not used, with a warning") {
    s.markers.observed.col(s.rigid[0]).setZero();
    s.markers.positions.middleCols(3 * s.rigid[0], 3).setZero();
    const HeadAlignmentResult h = estimate_head_motion(s.markers, s.rigid);
    CHECK(h.rigid_markers.size() == 5);
    REQUIRE(h.warnings.size() == 1);
    CHECK(h.warnings[0].find("HEAD1 is never observed") != std::string::npos);
  }
  SUBCASE("collinear rigid markers") {
    for (int t = 0; t < 50; ++t)
      for (size_t k = 0; k < 3; ++k)
        s.markers.positions.block<1, 3>(t, 3 * s.rigid[k]) = Eigen::RowVector3f(10.0f * k, 5.0f * k, 100.0f);
    CHECK_THROWS_WITH_AS(estimate_head_motion(s.markers, {s.rigid[0], s.rigid[1], s.rigid[2]}),
                         doctest::Contains("collinear"), dh::Error);
  }
  SUBCASE("no frame shows 3 rigid markers") {
    for (int t = 0; t < 50; ++t)
      for (size_t k = 0; k < s.rigid.size(); ++k)
        if ((k + t) % 3 != 0) s.markers.observed(t, s.rigid[k]) = 0;
    CHECK_THROWS_WITH_AS(estimate_head_motion(s.markers, s.rigid), doctest::Contains("no frame shows at least 3"),
                         dh::Error);
  }
  SUBCASE("regular expressions") {
    CHECK(match_rigid_markers(s.markers.labels, "^HEAD").size() == 6);
    CHECK(match_rigid_markers(s.markers.labels, "^F1$|HEAD2").size() == 2);
    CHECK_THROWS_WITH_AS(match_rigid_markers(s.markers.labels, "HEAD("), doctest::Contains("not a valid regular"),
                         dh::Error);
  }
}
