// Head poses re-estimated from every marker with the modes as the deformation model
// (offline/sparse/model_head_motion.h): on a synthetic capture with a known face model and head motion, and
// only 3 rigid markers, poses started 0.5 deg off come back to the true ones. (The sample-level measure, 5
// forehead markers against the oracle, is in test_sample_holdout.cpp.)
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>

#include "common/error.h"
#include "sparse/head_motion.h"
#include "sparse/model_head_motion.h"
#include "sparse/synthetic_capture.h"

using namespace dh;

TEST_CASE("poses from every marker: a known model and poses started off recover the true poses") {
  test::SyntheticCaptureOptions o;
  o.frames = 400;
  o.markers = 60;
  o.rigid = 3;
  o.paper_missing = true;
  const test::SyntheticCapture c = test::make_synthetic_capture(o);
  const int T = c.markers.frame_count(), N = c.markers.marker_count();
  std::vector<int> frames(T), keep(N);
  for (int t = 0; t < T; ++t) frames[t] = t;
  for (int j = 0; j < N; ++j) keep[j] = j;
  // True pose capture → head: head = Rᵀ (capture − t). Started off by 0.5 deg about a random axis and 1 mm.
  test::Rng rng(7);
  std::vector<Eigen::Matrix3d> R(T);
  std::vector<Eigen::Vector3d> t(T);
  for (int f = 0; f < T; ++f) {
    const Eigen::Vector3d axis = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    const Eigen::Matrix3d off = Eigen::AngleAxisd(0.5 * M_PI / 180, axis).toRotationMatrix();
    R[f] = off * c.rotation[f].transpose();
    t[f] = -R[f] * c.translation[f] + Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) / std::sqrt(3.0);
  }
  Eigen::VectorXd sigma(o.modes);
  for (int k = 0; k < o.modes; ++k) sigma[k] = o.sigma[k];
  ModelHeadMotionOptions options;
  options.smoothing.half_window = 0;  // the per-frame fits themselves
  const ModelHeadMotionResult r = refine_head_motion_with_model(c.markers, frames, R, t, keep, c.mean, c.basis, sigma, options);
  REQUIRE(r.rotation.size() == static_cast<size_t>(T));
  std::vector<double> before(T), after(T), shift(T);
  for (int f = 0; f < T; ++f) {
    before[f] = rotation_angle_deg(R[f] * c.rotation[f]);
    after[f] = rotation_angle_deg(r.rotation[f] * c.rotation[f]);
    // Where the face's centre lands against where it should: translation and rotation together.
    const Eigen::Vector3d centre = c.translation[f];  // the head frame's origin, in the capture
    shift[f] = (r.rotation[f] * centre + r.translation[f]).norm();
  }
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::printf("poses from every marker: rotation error median %.3f -> %.3f deg, face centre %.3f mm; marker "
              "weights %.2f (rigid) .. %.2f\n",
              median(before), median(after), median(shift), r.marker_weight.head(o.rigid).minCoeff(),
              r.marker_weight.maxCoeff());
  CHECK(median(before) == doctest::Approx(0.5).epsilon(0.01));
  CHECK(median(after) < 0.08);  // measured 0.040 deg: 60 markers at 0.2 mm noise
  CHECK(median(shift) < 0.15);  // measured 0.057 mm
  CHECK(r.change_median_deg == doctest::Approx(0.5).epsilon(0.2));
}

TEST_CASE("poses from every marker: a model that does not match the markers is refused") {
  MarkerSequence m;
  m.labels = {"A", "B", "C"};
  m.positions = RowMatrixXf::Zero(1, 9);
  m.observed = decltype(m.observed)::Ones(1, 3);
  CHECK_THROWS_WITH_AS(refine_head_motion_with_model(m, {0}, {Eigen::Matrix3d::Identity()}, {Eigen::Vector3d::Zero()},
                                                     {0, 1, 2}, Eigen::VectorXd::Zero(6), Eigen::MatrixXd::Zero(6, 1),
                                                     Eigen::VectorXd::Ones(1)),
                       doctest::Contains("does not match"), Error);
}
