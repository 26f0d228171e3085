// ctest: one-process
// The marker layout and the paper's occlusion pattern (§3: 77 % always seen, 17 % in 70–95 % of the
// frames, 6 % in under 50 %, mostly lips, missing when the lips are closed, pressed or rounded).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "synth/marker_layout.h"
#include "synth/random.h"
#include "synth/sample_dataset.h"
#include "synth_test_util.h"

using namespace dh;

TEST_CASE("marker layout: 209 markers, 45 on the lip contours, rigid HEAD markers, denser where it moves") {
  const FaceBasis face = load_face_basis(test::assets_dir() / "ict-face" / "ict_face_basis.bin");
  const MarkerLayout layout = make_marker_layout(face);
  CHECK(layout.marker_count() == 209);
  CHECK(layout.lip_markers().size() == 45);
  const auto head = layout.head_markers();
  CHECK(head.size() == 12);
  std::set<std::string> unique(layout.labels.begin(), layout.labels.end());
  CHECK(unique.size() == layout.labels.size());
  for (int i : head) {
    CHECK(layout.labels[i].starts_with("HEAD"));
    CHECK(layout.max_displacement[i] <= 0.1001f);  // rigid: no mouth shape moves it (mm at weight 1)
  }
  // Barycentrics valid, positions on the surface they name.
  for (int i = 0; i < layout.marker_count(); ++i) {
    CHECK(layout.barycentrics.row(i).minCoeff() >= 0.0f);
    CHECK(layout.barycentrics.row(i).sum() == doctest::Approx(1.0f).epsilon(1e-5));
  }
  // Spread wide (forehead to temples), so a rigid fit is precise.
  Eigen::Vector3f lo = layout.neutral.row(head[0]), hi = lo;
  for (int i : head) lo = lo.cwiseMin(layout.neutral.row(i).transpose()), hi = hi.cwiseMax(layout.neutral.row(i).transpose());
  CHECK(hi.x() - lo.x() > 120.0f);
  CHECK(hi.y() - lo.y() > 60.0f);
  // Upper and lower lips: jawOpen drags the lower lip markers far more than the upper ones.
  const int jaw = face.shape_index("jawOpen");
  double upper = 0, lower = 0;
  int nu = 0, nl = 0;
  for (int i = 0; i < layout.marker_count(); ++i) {
    const double dy = layout.deltas[jaw](i, 1);
    if (layout.regions[i] == MarkerRegion::LipUpperInner || layout.regions[i] == MarkerRegion::LipUpperOuter)
      upper += dy, ++nu;
    if (layout.regions[i] == MarkerRegion::LipLowerInner || layout.regions[i] == MarkerRegion::LipLowerOuter)
      lower += dy, ++nl;
  }
  CHECK(nu == 23);
  CHECK(nl == 22);
  CHECK(lower / nl < -15.0);           // mm
  CHECK(upper / nu > 0.5 * lower / nl);
  // Inner lip markers lie inside the outer contour (closer to the mouth centre line).
  for (int i = 0; i < layout.marker_count(); ++i)
    if (layout.regions[i] == MarkerRegion::LipUpperInner) CHECK(layout.neutral(i, 1) < -28.0f);
  // Denser where it moves: nearest-neighbour spacing of face markers that move a lot is smaller.
  std::vector<std::pair<float, double>> motion_spacing;
  for (int i = 0; i < layout.marker_count(); ++i) {
    if (layout.regions[i] != MarkerRegion::Face) continue;
    double nn = 1e30;
    for (int j = 0; j < layout.marker_count(); ++j)
      if (j != i) nn = std::min<double>(nn, (layout.neutral.row(i) - layout.neutral.row(j)).norm());
    motion_spacing.push_back({layout.max_displacement[i], nn});
  }
  std::sort(motion_spacing.begin(), motion_spacing.end(), [](auto& a, auto& b) { return a.first > b.first; });
  const std::size_t q = motion_spacing.size() / 4;
  double fast = 0, slow = 0;
  for (std::size_t k = 0; k < q; ++k) fast += motion_spacing[k].second, slow += motion_spacing[motion_spacing.size() - 1 - k].second;
  MESSAGE("face marker spacing: most-moving quarter " << fast / q << " mm, least-moving quarter " << slow / q << " mm");
  CHECK(fast < 0.85 * slow);
}

namespace {

struct Buckets {
  double always = 0, partly = 0, rarely = 0, other = 0;
};

Buckets buckets_of(const RowMatrixXu8& observed) {
  Buckets b;
  const int T = static_cast<int>(observed.rows()), N = static_cast<int>(observed.cols());
  for (int i = 0; i < N; ++i) {
    const double rate = observed.col(i).cast<double>().sum() / T;
    if (rate == 1.0)
      b.always += 1.0 / N;
    else if (rate >= 0.70 && rate <= 0.95)
      b.partly += 1.0 / N;
    else if (rate < 0.5)
      b.rarely += 1.0 / N;
    else
      b.other += 1.0 / N;
  }
  return b;
}

double correlation(const Eigen::VectorXd& a0, const Eigen::VectorXd& b0) {
  const Eigen::VectorXd a = a0.array() - a0.mean(), b = b0.array() - b0.mean();
  return a.dot(b) / std::sqrt(a.squaredNorm() * b.squaredNorm());
}

void check_paper_statistics(const SampleDataset& d) {
  const Buckets b = buckets_of(d.markers.observed);
  MESSAGE("T = " << d.markers.frame_count() << ": always " << 100 * b.always << " %, 70-95 % " << 100 * b.partly
                 << " %, < 50 % " << 100 * b.rarely << " %, other " << 100 * b.other << " %");
  CHECK(b.always == doctest::Approx(0.77).epsilon(0.04 / 0.77));
  CHECK(b.partly == doctest::Approx(0.17).epsilon(0.03 / 0.17));
  CHECK(b.rarely == doctest::Approx(0.06).epsilon(0.02 / 0.06));
  CHECK(b.other < 0.02);
  // HEAD markers always seen (head-motion compensation needs them).
  for (int i : d.layout.head_markers()) CHECK(d.markers.observed.col(i).cast<int>().sum() == d.markers.frame_count());
  // Occlusions concentrate on the lips; the rarely-seen ones are mostly lip markers.
  double missing = 0, lip_missing = 0;
  int rarely = 0, rarely_lip = 0;
  const auto lips = d.layout.lip_markers();
  const int T = d.markers.frame_count();
  for (int i = 0; i < d.markers.marker_count(); ++i) {
    const double m = T - d.markers.observed.col(i).cast<double>().sum();
    const bool lip = std::find(lips.begin(), lips.end(), i) != lips.end();
    missing += m;
    if (lip) lip_missing += m;
    if (m / T > 0.5) ++rarely, rarely_lip += lip;
  }
  MESSAGE("lip share of missing entries " << 100 * lip_missing / missing << " %, rarely-seen on lips " << rarely_lip
                                          << "/" << rarely);
  CHECK(lip_missing / missing > 0.75);
  CHECK(rarely_lip >= 0.8 * rarely);
  // Correlated with the mouth state, not independent drops: missing goes with closed/pressed/rounded lips,
  // far more than for the same count of drops at random frames.
  Rng rng(7, "test");
  double corr = 0, corr_random = 0;
  int n = 0;
  for (int i : lips) {
    const Eigen::VectorXd m = (1.0 - d.markers.observed.col(i).cast<double>().array()).matrix();
    if (m.sum() == 0) continue;
    Eigen::VectorXd shuffled = m;
    for (int t = T - 1; t > 0; --t) std::swap(shuffled[t], shuffled[rng.below(t + 1)]);
    corr += correlation(m, d.occlusion.mouth_closure);
    corr_random += correlation(shuffled, d.occlusion.mouth_closure);
    ++n;
  }
  corr /= n;
  corr_random /= n;
  MESSAGE("corr(missing, mouth state) over " << n << " lip markers: " << corr << " (random drops: " << corr_random << ")");
  CHECK(corr > 0.3);
  CHECK(std::abs(corr_random) < 0.1);
  // The face markers that go missing do so with the mouth state or, at the sides, with head yaw (the side
  // turning away from the cameras: yaw > 0 turns +x away).
  int yaw_driven = 0;
  for (int i = 0; i < d.markers.marker_count(); ++i) {
    if (d.layout.regions[i] != MarkerRegion::Face) continue;
    const Eigen::VectorXd m = (1.0 - d.markers.observed.col(i).cast<double>().array()).matrix();
    if (m.sum() == 0) continue;
    const double with_yaw = correlation(m, (d.layout.neutral(i, 0) > 0 ? 1.0 : -1.0) * d.head.yaw_rad);
    const double with_mouth = correlation(m, d.occlusion.mouth_closure);
    CAPTURE(d.layout.labels[i]);
    CHECK(std::max(with_yaw, with_mouth) > 0.15);  // random drops: ~0 ± 0.03
    yaw_driven += with_yaw > 0.5;
  }
  CHECK(yaw_driven >= 2);
  // The inner-lip markers are gone in frames where the mouth is clearly closed, seen where it is wide open.
  const Eigen::VectorXd& mouth = d.occlusion.mouth_closure;
  std::vector<int> order(T);
  for (int t = 0; t < T; ++t) order[t] = t;
  std::sort(order.begin(), order.end(), [&](int x, int y) { return mouth[x] > mouth[y]; });
  double seen_closed = 0, seen_open = 0, inner = 0;
  for (int i = 0; i < d.markers.marker_count(); ++i) {
    if (d.layout.regions[i] != MarkerRegion::LipUpperInner && d.layout.regions[i] != MarkerRegion::LipLowerInner) continue;
    for (int k = 0; k < T / 10; ++k) {
      seen_closed += d.markers.observed(order[k], i);
      seen_open += d.markers.observed(order[T - 1 - k], i);
    }
    inner += T / 10;
  }
  MESSAGE("inner-lip markers seen: " << 100 * seen_closed / inner << " % of the most-closed tenth, " << 100 * seen_open / inner
                                     << " % of the most-open tenth");
  CHECK(seen_closed / inner < 0.35);
  CHECK(seen_open / inner > 0.8);
}

}  // namespace

TEST_CASE("occlusion: the paper's observation-rate buckets, on lips, with the mouth state (short sequence)") {
  const SampleDataset d = synthesize_sample(test::short_options(1200));
  check_paper_statistics(d);
}

TEST_CASE("occlusion: the same on the whole default capture (apfel) and on the other one (facial)") {
  SynthOptions o = test::short_options(0);
  check_paper_statistics(synthesize_sample(o));
  o.capture = "facial";
  check_paper_statistics(synthesize_sample(o));
}

TEST_CASE("markers: noise level, head motion and truth frames agree") {
  const SampleDataset d = synthesize_sample(test::short_options(1200));
  const int T = d.markers.frame_count(), N = d.markers.marker_count();
  double se = 0, mean = 0;
  long n = 0;
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < N; ++i)
      if (d.markers.observed(t, i)) {
        const Eigen::Vector3f e = d.markers.position(t, i) - d.markers_capture.block<1, 3>(t, 3 * i).transpose();
        se += e.squaredNorm();
        mean += e.sum();
        n += 3;
      } else {
        CHECK(d.markers.position(t, i).isZero());
      }
  const double rms = std::sqrt(se / n);
  MESSAGE("marker noise RMS per axis " << rms << " mm, mean " << mean / n);
  CHECK(rms == doctest::Approx(0.2).epsilon(0.05));
  CHECK(std::abs(mean / n) < 0.01);
  // capture = R · head + t, frame by frame; rotation orthonormal; the motion is plausible (a few degrees).
  double max_angle = 0;
  for (int t = 0; t < T; t += 37) {
    const Eigen::Matrix3d& R = d.head.rotation[t];
    CHECK((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    CHECK(R.determinant() == doctest::Approx(1.0));
    max_angle = std::max(max_angle, Eigen::AngleAxisd(R).angle() * 180 / std::numbers::pi);
    for (int i = 0; i < N; i += 13) {
      const Eigen::Vector3d head = d.markers_head.block<1, 3>(t, 3 * i).transpose().cast<double>();
      const Eigen::Vector3d cap = d.markers_capture.block<1, 3>(t, 3 * i).transpose().cast<double>();
      CHECK((R * head + d.head.translation[t] - cap).norm() < 1e-3);
    }
  }
  CHECK(max_angle > 2.0);
  CHECK(max_angle < 25.0);
  // Head-frame truth = the layout on the frame's weights.
  const FaceBasis& face = d.face;
  for (int t = 0; t < T; t += 101) {
    const RowMatrixX3f X = face.deformed(std::span<const float>(d.track.weights.row(t).data(), face.shape_count()));
    for (int i = 0; i < N; i += 7) {
      const Eigen::Vector3f p = face.surface_point(X, d.layout.triangles[i], d.layout.barycentrics.row(i).transpose());
      CHECK((p - d.markers_head.block<1, 3>(t, 3 * i).transpose()).norm() < 1e-3f);
    }
  }
}
