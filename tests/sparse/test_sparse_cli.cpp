// ctest: one-process
// `densehead sparse` as a user runs it, on small captures written with our C3D / TRC / CSV writers: every
// degenerate input of issue 3 gives its message and its exit code (0 = handled with a warning, 1 = error,
// and then no output file).
#include <doctest/doctest.h>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "common/run_command.h"
#include "formats/marker_io.h"
#include "sparse/synthetic_capture.h"

using namespace dh;
using dh::test::CommandResult;
using dh::test::SyntheticCaptureOptions;

namespace {

std::filesystem::path cli_dir() {
  const std::filesystem::path dir = std::filesystem::path(DENSEHEAD_TEST_OUTPUT_DIR) / "sparse_cli";
  std::filesystem::create_directories(dir);
  return dir;
}

// 300 frames, 60 markers (6 HEAD), 7 modes, head motion, 0.2 mm noise, the paper's missing pattern.
dh::test::SyntheticCapture small_capture(std::uint64_t seed = 31) {
  SyntheticCaptureOptions o;
  o.frames = 300;
  o.markers = 60;
  o.seed = seed;
  return dh::test::make_synthetic_capture(o);
}

void hide(MarkerSequence& m, int t, int i) {
  m.observed(t, i) = 0;
  m.positions.block<1, 3>(t, 3 * i).setZero();
}

// The marker CSV layout of formats/marker_io.h (frame,time,<label>_x,…; missing = empty fields).
void write_csv(const std::filesystem::path& path, const MarkerSequence& m) {
  std::ofstream out(path);
  out << "frame,time";
  for (const auto& label : m.labels) out << ',' << label << "_x," << label << "_y," << label << "_z";
  out << '\n';
  out.precision(9);
  for (int t = 0; t < m.frame_count(); ++t) {
    out << t + 1 << ',' << t / m.rate_hz;
    for (int i = 0; i < m.marker_count(); ++i) {
      if (m.is_observed(t, i))
        out << ',' << m.positions(t, 3 * i) << ',' << m.positions(t, 3 * i + 1) << ','
            << m.positions(t, 3 * i + 2);
      else
        out << ",,,";
    }
    out << '\n';
  }
}

struct SparseRun {
  CommandResult run;
  std::filesystem::path json;
};

// Writes `markers` as NAME.(c3d|trc|csv), runs `densehead sparse` on it with `arguments`.
SparseRun run_sparse(const std::string& name, const MarkerSequence& markers,
                     const std::string& arguments = "", const std::string& format = "c3d") {
  const std::filesystem::path input = cli_dir() / (name + "." + format);
  if (format == "c3d") write_c3d(input, markers);
  if (format == "trc") write_trc(input, markers);
  if (format == "csv") write_csv(input, markers);
  SparseRun r;
  r.json = cli_dir() / (name + ".json");
  std::filesystem::remove(r.json);
  r.run = dh::test::run_command(std::string(DENSEHEAD_BINARY) + " sparse --markers '" + input.string() +
                                "' --out '" + r.json.string() + "' " + arguments);
  INFO("densehead sparse output:\n" << r.run.output);
  return r;
}

bool has(const CommandResult& r, const std::string& text) {
  return r.output.find(text) != std::string::npos;
}

nlohmann::json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

}  // namespace

TEST_CASE("densehead sparse: a clean capture (C3D, TRC and CSV) gives sparse.json and exit 0") {
  const auto s = small_capture();
  for (const std::string format : {"c3d", "trc", "csv"}) {
    CAPTURE(format);
    const SparseRun r = run_sparse("clean_" + format, s.markers, "--modes 5", format);
    INFO(r.run.output);
    CHECK(r.run.exit_code == 0);
    CHECK(has(r.run, "5 modes"));
    CHECK(has(r.run, "poses smoothed over"));
    REQUIRE(std::filesystem::exists(r.json));
    const auto j = read_json(r.json);
    CHECK(j["modes"].size() == 5);
    CHECK(j["dropped_markers"].empty());
    CHECK(j["head_motion"]["pose_smoothing_frames"].get<int>() > 0);
  }
}

TEST_CASE("densehead sparse: a marker never observed is named and dropped with a warning (exit 0)") {
  auto s = small_capture();
  for (int t = 0; t < 300; ++t) hide(s.markers, t, 4);  // F5
  const SparseRun r = run_sparse("never_observed", s.markers);
  INFO(r.run.output);
  CHECK(r.run.exit_code == 0);
  CHECK(has(r.run, "warning: marker F5 is never observed; dropped"));
  CHECK(has(r.run, "dropped (never observed): F5"));
  REQUIRE(std::filesystem::exists(r.json));
  const auto j = read_json(r.json);
  CHECK(j["labels"].size() == 59);
  REQUIRE(j["dropped_markers"].size() == 1);
  CHECK(j["dropped_markers"][0] == "F5");
}

TEST_CASE("densehead sparse: R too small for q falls back to mean-imputed PCA and says so (exit 0)") {
  auto s = small_capture();
  // Every marker but F1 and F2 is missing somewhere (the rigid ones one at a time: 5 of 6 stay visible).
  for (int i = 2; i < 54; ++i) hide(s.markers, (i * 13) % 300, i);
  for (int k = 0; k < 6; ++k)
    for (int t = k; t < 300; t += 7) hide(s.markers, t, s.rigid[k]);
  const SparseRun r = run_sparse("small_r", s.markers, "--modes 7");
  INFO(r.run.output);
  CHECK(r.run.exit_code == 0);
  CHECK(has(r.run,
            "only 2 markers (6 coordinates) are seen in every frame, fewer than the 7 modes need; "
            "initialising from PCA of the mean-imputed data instead"));
  CHECK(has(r.run, "initialisation mean-imputed-pca"));
  REQUIRE(std::filesystem::exists(r.json));
  const auto j = read_json(r.json);
  CHECK(j["pca"]["initialisation"] == "mean-imputed-pca");
  CHECK(j["always_observed"].size() == 2);
  CHECK(j["modes"].size() == 7);
}

TEST_CASE("densehead sparse: q larger than the data allow is an error (exit 1, no output)") {
  SUBCASE("more modes than frames and coordinates allow") {
    SyntheticCaptureOptions o;  // few markers, so that a q the command line allows (≤ 64) is too many
    o.frames = 300;
    o.markers = 15;
    const auto s = dh::test::make_synthetic_capture(o);
    const SparseRun r = run_sparse("q_too_large", s.markers, "--modes 60");
    INFO(r.run.output);
    CHECK(r.run.exit_code == 1);
    CHECK(has(r.run, "cannot compute 60 modes: 300 usable frames and 15 markers allow at most 45"));
    CHECK(!std::filesystem::exists(r.json));
  }
  SUBCASE("more modes than directions the data vary in") {
    SyntheticCaptureOptions o;
    o.frames = 300;
    o.markers = 60;
    o.modes = 3;
    o.sigma = {30, 20, 10};
    o.noise_mm = 0;
    o.paper_missing = false;
    o.head_motion = false;  // exactly rank 3 after alignment (no pose error to add directions)
    o.seed = 32;
    const auto s = dh::test::make_synthetic_capture(o);
    const SparseRun r = run_sparse("rank_too_small", s.markers, "--modes 5");
    INFO(r.run.output);
    CHECK(r.run.exit_code == 1);
    CHECK(has(r.run, "cannot compute 5 modes: the data vary in only 3 independent directions"));
    CHECK(!std::filesystem::exists(r.json));
  }
}

TEST_CASE(
    "densehead sparse: frames with nothing observed or fewer than 3 rigid markers are excluded (exit 0)") {
  auto s = small_capture();
  for (int t = 10; t < 15; ++t)  // 2 of the 6 rigid markers visible
    for (int k = 2; k < 6; ++k) hide(s.markers, t, s.rigid[k]);
  for (int t = 50; t < 53; ++t)  // nothing at all
    for (int i = 0; i < 60; ++i) hide(s.markers, t, i);
  const SparseRun r = run_sparse("excluded_frames", s.markers, "", "trc");
  INFO(r.run.output);
  CHECK(r.run.exit_code == 0);
  CHECK(has(r.run,
            "excluded 8 of 300 frames with fewer than 3 of the 6 rigid markers visible (they cannot be "
            "aligned); 3 of them have no marker observed at all"));
  CHECK(has(r.run,
            "frames: 300 in, 292 aligned, 292 used, 8 excluded (8 with fewer than 3 rigid markers visible, "
            "3 with nothing observed, 0 with only rigid markers)"));
  REQUIRE(std::filesystem::exists(r.json));
  const auto j = read_json(r.json);
  CHECK(j["head_motion"]["excluded_frames"].size() == 8);
  CHECK(j["head_motion"]["excluded_frames"][0] == 10);
  CHECK(j["head_motion"]["frames_without_markers"] == 3);
}

TEST_CASE("densehead sparse: inputs that cannot be used are errors naming the problem (exit 1, no output)") {
  auto s = small_capture();
  SUBCASE("no frame shows 3 rigid markers") {
    for (int t = 0; t < 300; ++t)
      for (int k = 0; k < 6; ++k)
        if ((k + t) % 3) hide(s.markers, t, s.rigid[k]);
    const SparseRun r = run_sparse("no_alignable_frame", s.markers);
    CHECK(r.run.exit_code == 1);
    CHECK(has(r.run, "no frame shows at least 3 of the rigid markers"));
    CHECK(!std::filesystem::exists(r.json));
  }
  SUBCASE("a rigid pattern matching fewer than 3 markers") {
    const SparseRun r = run_sparse("bad_pattern", s.markers, "--rigid-markers '^NOSE'");
    CHECK(r.run.exit_code == 1);
    CHECK(has(r.run, "--rigid-markers: the rigid-marker pattern '^NOSE' matches 0 of the 60 markers"));
    CHECK(!std::filesystem::exists(r.json));
  }
  SUBCASE("a bad --pose-smoothing") {
    const SparseRun r = run_sparse("bad_smoothing", s.markers, "--pose-smoothing often");
    CHECK(r.run.exit_code == 1);
    CHECK(has(r.run, "--pose-smoothing: expected 'auto' or a number of frames >= 0, got 'often'"));
    CHECK(!std::filesystem::exists(r.json));
  }
  SUBCASE("a bad --pose-from-all-markers") {
    const SparseRun r = run_sparse("bad_passes", s.markers, "--pose-from-all-markers 11");
    CHECK(r.run.exit_code != 0);
    CHECK(has(r.run, "--pose-from-all-markers"));
    CHECK(!std::filesystem::exists(r.json));
  }
  SUBCASE("an input file that does not exist") {
    const std::string missing = (cli_dir() / "no_such_capture.c3d").string();
    const CommandResult r =
        dh::test::run_command(std::string(DENSEHEAD_BINARY) + " sparse --markers '" + missing + "' --out '" +
                              (cli_dir() / "none.json").string() + "'");
    CHECK(r.exit_code == 1);
    CHECK(has(r, "no_such_capture.c3d"));
  }
}

TEST_CASE("densehead sparse --rigid-markers none: a stabilised capture, no head-motion compensation") {
  SyntheticCaptureOptions o;
  o.frames = 300;
  o.markers = 60;
  o.head_motion = false;  // already in the head frame
  const dh::test::SyntheticCapture s = dh::test::make_synthetic_capture(o);
  const SparseRun r = run_sparse("stabilised", s.markers, "--rigid-markers none --modes 7");
  CHECK(r.run.exit_code == 0);
  CHECK(has(r.run, "head motion not compensated"));
  REQUIRE(std::filesystem::exists(r.json));
  std::ifstream in(r.json);
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["rigid_markers"].empty());
  CHECK(j["rigid_reference"].empty());
  CHECK(j["labels"].size() == 60);  // the HEAD markers are face markers now: nothing pins them
  // The modes span the true basis (3N × 7, orthonormal): the principal angles' cosines are near 1.
  REQUIRE(j["modes"].size() == 7);
  Eigen::MatrixXd modes(180, 7);
  for (int k = 0; k < 7; ++k)
    for (int i = 0; i < 60; ++i)
      for (int c = 0; c < 3; ++c) modes(3 * i + c, k) = j["modes"][k][i][c].get<double>();
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(modes).householderQ() * Eigen::MatrixXd::Identity(180, 7);
  const Eigen::VectorXd cosines = Eigen::JacobiSVD<Eigen::MatrixXd>(q.transpose() * s.basis).singularValues();
  INFO("smallest cosine " << cosines.minCoeff());
  CHECK(cosines.minCoeff() > 0.99);
}

TEST_CASE("densehead sparse --pose-from-all-markers: the poses refitted to every marker, said and kept") {
  SyntheticCaptureOptions o;
  o.frames = 300;
  o.markers = 60;
  o.rigid = 3;  // few rigid markers: what the refit is for
  const dh::test::SyntheticCapture s = dh::test::make_synthetic_capture(o);
  const SparseRun plain = run_sparse("few_rigid", s.markers, "--modes 7");
  const SparseRun refit = run_sparse("few_rigid_refit", s.markers, "--modes 7 --pose-from-all-markers 2");
  CHECK(plain.run.exit_code == 0);
  CHECK(refit.run.exit_code == 0);
  CHECK(has(refit.run, "head poses refined from every marker (pass 2)"));
  REQUIRE(std::filesystem::exists(plain.json));
  REQUIRE(std::filesystem::exists(refit.json));
  // The modes span the true basis at least as closely as with the rigid fits alone.
  const auto smallest_cosine = [&](const std::filesystem::path& path) {
    const nlohmann::json j = read_json(path);
    Eigen::MatrixXd modes(180, 7);
    for (int k = 0; k < 7; ++k)
      for (int i = 0; i < 60; ++i)
        for (int c = 0; c < 3; ++c) modes(3 * i + c, k) = j["modes"][k][i][c].get<double>();
    const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(modes).householderQ() * Eigen::MatrixXd::Identity(180, 7);
    return Eigen::JacobiSVD<Eigen::MatrixXd>(q.transpose() * s.basis).singularValues().minCoeff();
  };
  const double before = smallest_cosine(plain.json), after = smallest_cosine(refit.json);
  std::printf("sparse --pose-from-all-markers 2 (3 rigid markers): smallest cosine to the true modes %.5f -> %.5f\n",
              before, after);
  // Closer than before, not merely as close: the option must have changed the poses (measured 0.98396 ->
  // 0.98445; the sample-level effect, 2.79x -> 1.44x the oracle: test_sample_holdout.cpp).
  CHECK(after > before);
  CHECK(after > 0.98);
}

TEST_CASE("densehead sparse --help documents the options") {
  const CommandResult r = dh::test::run_command(std::string(DENSEHEAD_BINARY) + " sparse --help");
  CHECK(r.exit_code == 0);
  for (const char* option : {"--markers", "--out", "--modes", "--variance", "--rigid-markers",
                             "--pose-smoothing", "--pose-from-all-markers", "--tolerance", "--max-iterations",
                             "--coefficients"})
    CHECK(has(r, option));
}
