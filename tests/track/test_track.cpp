// The coefficient track type (track/track.h) and its CSV form (track/track_csv.h): a known track written and
// read back bit for bit, resampling against values computed by hand, every malformed file throwing
// dh::Error that names the file, the line (and column) and what was expected; and the track that
// `densehead sparse --coefficients` writes, read back through the same type.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>

#include "common/error.h"
#include "common/run_command.h"
#include "formats/marker_io.h"
#include "sparse/synthetic_capture.h"
#include "track/track.h"
#include "track/track_csv.h"

namespace fs = std::filesystem;
using dh::Track;

namespace {

fs::path save(const std::string& text, const std::string& name) {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "track_csv";
  fs::create_directories(dir);
  const fs::path path = dir / name;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return path;
}

Track known_track() {
  Track t;
  t.mode_names = {"jaw", "lips"};
  t.times = Eigen::VectorXd::LinSpaced(5, 0.0, 4.0 / 120.0);
  t.coefficients.resize(5, 2);
  t.coefficients << 0, 1, 1.5f, -2, 3, 0.1f, 1e-7f, 12345.678f, -0.333333343f, 7;
  t.phonemes = {"", "m", "m", "ɑ̃", "a"};
  t.rate_hz = 120;
  return t;
}

void check_error(const std::string& text, const std::string& name,
                 std::initializer_list<std::string> fragments) {
  const fs::path path = save(text, name);
  try {
    dh::read_track_csv(path);
    FAIL("no error for " << name);
  } catch (const dh::Error& e) {
    const std::string message = e.what();
    INFO(message);
    CHECK(message.find(path.string()) != std::string::npos);
    for (const std::string& f : fragments) CHECK(message.find(f) != std::string::npos);
  }
}

}  // namespace

TEST_CASE("track CSV: write then read gives the same track, bit for bit") {
  const Track t = known_track();
  const fs::path path = save("", "round_trip.csv");
  dh::write_track_csv(path, t);
  const Track back = dh::read_track_csv(path);
  CHECK(back.mode_names == t.mode_names);
  CHECK(back.phonemes == t.phonemes);
  CHECK(back.times == t.times);
  CHECK(back.coefficients == t.coefficients);
  CHECK(back.rate_hz == 120.0);
  // Without phonemes there is no phoneme column.
  Track plain = t;
  plain.phonemes.clear();
  dh::write_track_csv(path, plain);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  CHECK(header == "time,jaw,lips");
  CHECK(!dh::read_track_csv(path).has_phonemes());
}

TEST_CASE("track: sampling and resampling interpolate linearly and keep the phoneme at or before t") {
  const Track t = known_track();
  const Eigen::VectorXf mid = dh::sample_track(t, 0.5 / 120.0);  // halfway between rows 0 and 1
  CHECK(mid[0] == doctest::Approx(0.75));
  CHECK(mid[1] == doctest::Approx(-0.5));
  CHECK(dh::sample_track(t, -1.0)[1] == 1.0f);  // clamped to the ends
  CHECK(dh::sample_track(t, 99.0)[1] == 7.0f);
  const Track r = dh::resample_track(t, 240.0);
  REQUIRE(r.frame_count() == 9);
  CHECK(r.rate_hz == 240.0);
  CHECK(r.times[3] == doctest::Approx(3.0 / 240.0));
  CHECK(r.coefficients(3, 0) == doctest::Approx(0.5 * (1.5 + 3)));
  CHECK(r.coefficients(4, 1) == doctest::Approx(0.1));
  CHECK(r.phonemes[1] == "");
  CHECK(r.phonemes[2] == "m");
  CHECK(r.phonemes[7] == "ɑ̃");
  CHECK(dh::uniform_rate(r.times) == 240.0);
  Eigen::VectorXd uneven = r.times;
  uneven[4] += 1e-4;
  CHECK(dh::uniform_rate(uneven) == 0.0);
}

TEST_CASE("track CSV: malformed files name the file, the line and what was expected") {
  check_error("", "empty.csv", {"line 1", "empty file"});
  check_error("t,a\n0,1\n", "no_time.csv", {"line 1, column 1", "`time`"});
  check_error("time,a\n", "no_rows.csv", {"line 2", "no frames"});
  check_error("time,a,phoneme\n0,1,m\n0.1,2\n", "width.csv", {"line 3", "expected 3 values"});
  check_error("time,a\n0,1\n0,2\n", "not_increasing.csv", {"line 3, column 1", "times must increase"});
  check_error("time,a,b\n0,1,x\n", "nan.csv", {"line 2, column 3", "b is 'x'"});
  check_error("time,a\n0,inf\n", "inf.csv", {"line 2, column 2", "finite"});
}

TEST_CASE("track CSV: the writer refuses what the reader could not read back, and writes nothing") {
  Track t = known_track();
  t.phonemes[2] = "a,b";
  const fs::path path = save("", "refused.csv");
  fs::remove(path);
  CHECK_THROWS_AS(dh::write_track_csv(path, t), dh::Error);
  CHECK(!fs::exists(path));
  t = known_track();
  t.times[3] = t.times[2];
  CHECK_THROWS_WITH_AS(dh::write_track_csv(path, t), doctest::Contains("frame 3"), dh::Error);
  CHECK(!fs::exists(path));
}

TEST_CASE(
    "densehead sparse --coefficients writes a track the library reads: one row per frame, canonical order") {
  dh::test::SyntheticCaptureOptions o;
  o.frames = 300;
  o.markers = 60;
  const dh::test::SyntheticCapture capture = dh::test::make_synthetic_capture(o);
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "track_sparse";
  fs::create_directories(dir);
  dh::write_trc(dir / "capture.trc", capture.markers);
  fs::remove(dir / "t.csv");
  const dh::test::CommandResult run = dh::test::run_command(
      std::string(DENSEHEAD_BINARY) + " sparse -q --markers " + (dir / "capture.trc").string() + " --out " +
      (dir / "sparse.json").string() + " --coefficients " + (dir / "t.csv").string());
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const Track t = dh::read_track_csv(dir / "t.csv");
  CHECK(t.frame_count() == 300);
  CHECK(t.mode_names == dh::default_mode_names(7));
  CHECK(t.rate_hz == capture.markers.rate_hz);
  CHECK(t.times[1] == doctest::Approx(1.0 / capture.markers.rate_hz));
  // Canonical modes: the coefficients' spread decreases with the mode index.
  const Eigen::ArrayXf spread =
      (t.coefficients.rowwise() - t.coefficients.colwise().mean()).colwise().norm().array();
  for (int k = 1; k < 7; ++k) CHECK(spread[k] < spread[k - 1]);
}
