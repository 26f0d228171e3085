// The whole sparse stage (offline/sparse/sparse_modes.h) and sparse.json (formats/sparse_model_json.h).
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>
#include "common/atomic_file.h"
#include "common/dense_decompositions.h"
#include "common/error.h"
#include "sparse/sparse_model_file.h"
#include "sparse/sparse_modes.h"
#include "sparse/synthetic_capture.h"

using namespace dh;
using dh::test::make_synthetic_capture;
using dh::test::max_principal_angle_deg;
using dh::test::SyntheticCaptureOptions;

namespace {

// The generator's head frame → the estimated one (fixed rigid transform), from the rigid markers.
Eigen::Matrix4d head_frame_map(const dh::test::SyntheticCapture& s, const SparseModel& m,
                               const std::vector<int>& kept) {
  Eigen::Matrix<double, 3, Eigen::Dynamic> truth(3, m.rigid_markers.size()), ref(3, m.rigid_markers.size());
  for (size_t k = 0; k < m.rigid_markers.size(); ++k) {
    truth.col(k) = s.mean.segment<3>(3 * kept[m.rigid_markers[k]]);
    ref.col(k) = m.rigid_reference.row(k).transpose();
  }
  return rigid_procrustes(truth, ref);
}

void hide(dh::test::SyntheticCapture& s, int t, int i) {
  s.markers.observed(t, i) = 0;
  s.markers.positions.block<1, 3>(t, 3 * i).setZero();
}

std::filesystem::path output_dir() {
  const std::filesystem::path dir = std::filesystem::path(DENSEHEAD_TEST_OUTPUT_DIR) / "sparse";
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace

TEST_CASE("Sparse stage: head motion + missing data, recovered subspace in the head frame") {
  SyntheticCaptureOptions o;
  o.frames = 2000;
  o.seed = 21;
  const auto s = make_synthetic_capture(o);
  SparseModesOptions options;
  const SparseModesResult r = compute_sparse_modes(s.markers, options);
  const SparseModel& m = r.model;
  CHECK(m.marker_count() == 209);
  CHECK(m.mode_count() == 7);
  CHECK(m.rigid_markers.size() == 6);
  CHECK(r.excluded_frames.empty());
  CHECK(m.always_observed.size() == static_cast<size_t>(209 - s.partly_seen.size() - s.rarely_seen.size()));
  CHECK(m.observation_rate.minCoeff() > 0.2);
  CHECK(m.triangles.rows() == 0);

  // Truth basis expressed in the estimated head frame (rotate each marker's 3-vector).
  const Eigen::Matrix4d G = head_frame_map(s, m, r.kept_markers);
  Eigen::MatrixXd basis(627, 7);
  for (int i = 0; i < 209; ++i) basis.middleRows<3>(3 * i) = G.topLeftCorner<3, 3>() * s.basis.middleRows<3>(3 * i);
  const double angle = max_principal_angle_deg(m.modes, basis);
  double mean_error = 0;
  for (int i = 0; i < 209; ++i) {
    const Eigen::Vector3d truth = G.topLeftCorner<3, 3>() * s.mean.segment<3>(3 * i) + G.topRightCorner<3, 1>();
    // The model mean is the mean shape over the frames; the generator's coefficients have zero mean.
    mean_error = std::max(mean_error, (m.mean.segment<3>(3 * i) - truth).norm());
  }
  std::printf("[sparse] with head motion: subspace angle %.3f deg, max mean-shape error %.3f mm, "
              "rigid residual median %.3f mm, %d EM iterations\n",
              angle, mean_error, r.head.residual_median_mm, r.pca.iterations);
  // Alignment jitter (0.2 mm noise on 6 rigid markers, ~0.15 deg per frame before smoothing) adds rigid-motion
  // variance that tilts the weakest modes: 3.6 deg with per-frame poses, 2.65 deg with the (automatic) pose
  // smoothing — this head moves at up to 3 Hz, so the window stays short — against ~1 deg without head motion
  // (test_pca_missing).
  CHECK(angle < 3.2);
  CHECK(mean_error < 0.5);
}

TEST_CASE("Sparse stage degenerate inputs: messages, exclusions, drops") {
  SyntheticCaptureOptions o;
  o.frames = 300;
  o.seed = 22;
  auto s = make_synthetic_capture(o);
  SparseModesOptions options;

  SUBCASE("a marker never observed is named, dropped with a warning, and listed in sparse.json") {
    for (int t = 0; t < 300; ++t) hide(s, t, 4);
    const SparseModesResult r = compute_sparse_modes(s.markers, options);
    CHECK(r.model.marker_count() == 208);
    REQUIRE(r.dropped_markers.size() == 1);
    CHECK(r.dropped_markers[0] == "F5");
    bool warned = false;
    for (const auto& w : r.warnings) warned |= w.find("marker F5 is never observed; dropped") != std::string::npos;
    CHECK(warned);
    CHECK(std::find(r.model.labels.begin(), r.model.labels.end(), "F5") == r.model.labels.end());
    // Rigid indices are re-numbered into the kept markers.
    for (size_t k = 0; k < r.model.rigid_markers.size(); ++k)
      CHECK(r.model.labels[r.model.rigid_markers[k]].rfind("HEAD", 0) == 0);
  }
  SUBCASE("frames that cannot be aligned, or show nothing, or only rigid markers, are excluded and counted") {
    for (int t = 10; t < 15; ++t)
      for (size_t k = 2; k < s.rigid.size(); ++k) hide(s, t, s.rigid[k]);
    for (int i = 0; i < 209; ++i) hide(s, 50, i);
    for (int i = 0; i < 209; ++i)
      if (std::find(s.rigid.begin(), s.rigid.end(), i) == s.rigid.end()) hide(s, 60, i);
    const SparseModesResult r = compute_sparse_modes(s.markers, options);
    CHECK(r.head.excluded_frames.size() == 6);
    CHECK(r.frames_without_markers == 1);
    CHECK(r.frames_only_rigid == 1);
    CHECK(r.excluded_frames.size() == 7);
    CHECK(r.pca_frames.size() == 293);
    bool said = false;
    for (const auto& w : r.warnings)
      said |= w.find("excluded 6 of 300 frames with fewer than 3 of the 6 rigid markers visible") != std::string::npos &&
              w.find("1 of them have no marker observed at all") != std::string::npos;
    CHECK(said);
  }
  SUBCASE("a rigid pattern that matches fewer than 3 markers") {
    options.rigid_pattern = "^HEAD[12]$";
    CHECK_THROWS_WITH_AS(compute_sparse_modes(s.markers, options),
                         doctest::Contains("'^HEAD[12]$' matches 2 of the 209 markers"), dh::Error);
  }
  SUBCASE("no frame can be aligned") {
    for (int t = 0; t < 300; ++t)
      for (size_t k = 0; k < s.rigid.size(); ++k)
        if ((k + t) % 3) hide(s, t, s.rigid[k]);
    CHECK_THROWS_WITH_AS(compute_sparse_modes(s.markers, options), doctest::Contains("no frame shows at least 3"),
                         dh::Error);
  }
  SUBCASE("q larger than the data allow") {
    options.modes = 400;
    CHECK_THROWS_WITH_AS(compute_sparse_modes(s.markers, options), doctest::Contains("allow at most 299"),
                         dh::Error);
  }
}

TEST_CASE("sparse.json round trip, and its reader rejects bad files with the place") {
  SyntheticCaptureOptions o;
  o.frames = 400;
  o.seed = 23;
  const auto s = make_synthetic_capture(o);
  SparseModesOptions options;
  const SparseModesResult r = compute_sparse_modes(s.markers, options);
  SparseModelFile file = make_sparse_model_file(r, options);
  file.model.triangles.resize(2, 3);
  file.model.triangles << 0, 1, 2, 2, 3, 4;
  const auto path = output_dir() / "round_trip.json";
  write_sparse_model_json(path, file);
  const SparseModelFile back = read_sparse_model_json(path);
  CHECK(back.model.labels == file.model.labels);
  CHECK(back.model.rate_hz == file.model.rate_hz);
  CHECK(back.model.mean == file.model.mean);  // shortest round-trip doubles: exact
  CHECK(back.model.modes == file.model.modes);
  CHECK(back.model.sigma == file.model.sigma);
  CHECK(back.model.explained_variance == file.model.explained_variance);
  CHECK(back.model.rigid_markers == file.model.rigid_markers);
  CHECK(back.model.rigid_reference == file.model.rigid_reference);
  CHECK(back.model.always_observed == file.model.always_observed);
  CHECK(back.model.observation_rate == file.model.observation_rate);
  CHECK(back.model.triangles == file.model.triangles);
  CHECK(back.rigid_pattern == "^HEAD");
  CHECK(back.log.size() == file.log.size());
  CHECK(back.log.back().objective == file.log.back().objective);
  CHECK(back.stop_reason == "tolerance");
  CHECK(back.stop_message == file.stop_message);
  CHECK(back.iterations == r.pca.iterations);
  CHECK(back.input_frames == 400);
  CHECK(back.residual_median_mm == r.head.residual_median_mm);
  CHECK(back.initialisation == "reduced-pca");

  auto write_text = [&](const std::string& name, const std::string& text) {
    const auto p = output_dir() / name;
    write_file_atomic(p, text);
    return p;
  };
  const std::string good = sparse_model_json_text(file);
  CHECK_THROWS_WITH_AS(read_sparse_model_json(write_text("truncated.json", good.substr(0, good.size() / 2))),
                       doctest::Contains("truncated.json: at byte"), dh::Error);
  {
    std::string wrong = good;
    wrong.replace(wrong.find("densehead-sparse-model"), 22, "something-else-entirely");
    CHECK_THROWS_WITH_AS(read_sparse_model_json(write_text("format.json", wrong)),
                         doctest::Contains("at /format: expected \"densehead-sparse-model\""), dh::Error);
  }
  {
    nlohmann::json j = nlohmann::json::parse(good);
    j["modes"][2].erase(5);
    CHECK_THROWS_WITH_AS(read_sparse_model_json(write_text("short_mode.json", j.dump())),
                         doctest::Contains("at /modes/2: expected 209 elements, got 208"), dh::Error);
    j = nlohmann::json::parse(good);
    j["rigid_markers"][0] = 5000;
    CHECK_THROWS_WITH_AS(read_sparse_model_json(write_text("index.json", j.dump())),
                         doctest::Contains("at /rigid_markers/0: expected an integer in [0, 208]"), dh::Error);
    j = nlohmann::json::parse(good);
    j["mean"][3][1] = "x";
    CHECK_THROWS_WITH_AS(read_sparse_model_json(write_text("mean.json", j.dump())),
                         doctest::Contains("at /mean/3/1: expected a number"), dh::Error);
  }
  // Nothing is left behind when the output cannot be written.
  const auto missing_dir = output_dir() / "no_such_dir" / "sparse.json";
  CHECK_THROWS_AS(write_sparse_model_json(missing_dir, file), dh::Error);
  CHECK(!std::filesystem::exists(missing_dir));
}

// tests/fuzz (sparse_json target): a number beyond a double made nlohmann::json throw out_of_range (406), which
// the reader let through instead of an error naming the file. Minimised by libFuzzer to these 5 bytes.
TEST_CASE("sparse.json: fuzz regression number_beyond_double: an error naming the file") {
  const auto input =
      std::filesystem::path(DENSEHEAD_SOURCE_DIR) / "tests/fuzz/regressions/sparse_json/number_beyond_double.json";
  CHECK_THROWS_WITH_AS(read_sparse_model_json(input),
                       doctest::Contains("number_beyond_double.json: at a number: invalid JSON: "
                                         "[json.exception.out_of_range.406] number overflow parsing '4e871'"),
                       dh::Error);
}
