// TRC (OpenSim layout) and marker CSV: hand-written files with known values, the writer's exact text, round
// trips, and every bad-input case throwing dh::Error that names the file and the line.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <string>

#include "common/error.h"
#include "formats/marker_io.h"

namespace fs = std::filesystem;

namespace {

fs::path output_dir() {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "markers_text";
  fs::create_directories(dir);
  return dir;
}

fs::path save(const std::string& text, const std::string& name) {
  const fs::path path = output_dir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  return path;
}

std::string load(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

template <class Reader>
void check_error(Reader reader, const fs::path& path, std::initializer_list<std::string> fragments) {
  try {
    reader(path);
    FAIL("no error for " << path);
  } catch (const dh::Error& e) {
    const std::string message = e.what();
    INFO(message);
    CHECK(message.find(path.string()) != std::string::npos);
    for (const std::string& fragment : fragments) CHECK(message.find(fragment) != std::string::npos);
  }
}

void trc_error(const std::string& text, const std::string& name, std::initializer_list<std::string> fragments) {
  check_error([](const fs::path& p) { return dh::read_trc(p); }, save(text, name), fragments);
}
void csv_error(const std::string& text, const std::string& name, std::initializer_list<std::string> fragments) {
  check_error([](const fs::path& p) { return dh::read_marker_csv(p); }, save(text, name), fragments);
}

// The OpenSim layout: 5 header lines, a blank line, then rows. Units as given.
std::string trc_text(const std::string& units, const std::string& rows, int frames = 3, int markers = 2) {
  return "PathFileType\t4\t(X/Y/Z)\ttest.trc\n"
         "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
         "60.00\t60.00\t" +
         std::to_string(frames) + "\t" + std::to_string(markers) + "\t" + units +
         "\t60.00\t1\t3\n"
         "Frame#\tTime\tLipUpper\t\t\tChin\t\t\n"
         "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
         "\n" +
         rows;
}

const std::string kTrcRows =
    "1\t0.000000\t1.5\t-2.25\t3\t10\t20\t30\n"
    "2\t0.016667\t\t\t\t11\t21\t31\n"            // LipUpper missing (empty fields)
    "3\t0.033333\tnan\tNaN\tnan\t12.5\t22\t-32e1\n";  // LipUpper missing (nan)

}  // namespace

// ---- TRC ------------------------------------------------------------------------------------------------

TEST_CASE("TRC read: OpenSim layout, empty and nan fields are missing") {
  const dh::MarkerSequence s = dh::read_trc(save(trc_text("mm", kTrcRows), "good.trc"));
  REQUIRE(s.frame_count() == 3);
  REQUIRE(s.marker_count() == 2);
  CHECK(s.labels == std::vector<std::string>{"LipUpper", "Chin"});
  CHECK(s.rate_hz == 60.0);
  CHECK(s.position(0, 0) == Eigen::Vector3f(1.5f, -2.25f, 3.0f));
  CHECK(s.position(0, 1) == Eigen::Vector3f(10, 20, 30));
  CHECK(s.position(2, 1) == Eigen::Vector3f(12.5f, 22, -320));
  CHECK(s.is_observed(0, 0));
  CHECK(!s.is_observed(1, 0));
  CHECK(!s.is_observed(2, 0));
  CHECK(s.is_observed(2, 1));
  CHECK(s.position(1, 0) == Eigen::Vector3f::Zero());
}

TEST_CASE("TRC read: CRLF line ends, no blank line, trailing tabs") {
  std::string text = trc_text("mm", kTrcRows);
  text.replace(text.find("\n\n1\t"), 2, "\n");
  std::string crlf;
  for (char c : text) {
    if (c == '\n') crlf += "\t\r\n";
    else crlf += c;
  }
  const dh::MarkerSequence s = dh::read_trc(save(crlf, "crlf.trc"));
  REQUIRE(s.frame_count() == 3);
  CHECK(s.position(2, 1) == Eigen::Vector3f(12.5f, 22, -320));
  CHECK(!s.is_observed(1, 0));
}

TEST_CASE("TRC read: Units cm and m are converted to mm") {
  const dh::MarkerSequence cm = dh::read_trc(save(trc_text("cm", kTrcRows), "cm.trc"));
  CHECK(cm.position(0, 1) == Eigen::Vector3f(100, 200, 300));
  CHECK(cm.position(0, 0) == Eigen::Vector3f(15, -22.5f, 30));
  const dh::MarkerSequence m = dh::read_trc(save(trc_text("m", kTrcRows), "m.trc"));
  CHECK(m.position(0, 1) == Eigen::Vector3f(10000, 20000, 30000));
  CHECK(!m.is_observed(1, 0));
}

TEST_CASE("TRC write: exact OpenSim header lines, empty fields for missing markers, exact round trip") {
  dh::MarkerSequence s = dh::MarkerSequence::with_size(3, {"A", "B2"}, 120.0);
  s.observed << 1, 1, 0, 1, 1, 0;
  s.positions.row(0) << 1.5f, 2, 3, 0.1f, -1e-3f, 123456.7f;
  s.positions.row(1) << 0, 0, 0, 4, 5, 6;
  s.positions.row(2) << 7, 8, 9, 0, 0, 0;
  const fs::path path = output_dir() / "written.trc";
  dh::write_trc(path, s);
  const std::string text = load(path);
  const std::string expected_head =
      "PathFileType\t4\t(X/Y/Z)\twritten.trc\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
      "120\t120\t3\t2\tmm\t120\t1\t3\n"
      "Frame#\tTime\tA\t\t\tB2\t\t\n"
      "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
      "\n"
      "1\t0\t1.5\t2\t3\t0.1\t-0.001\t123456.7\n"
      "2\t0.008333333333333333\t\t\t\t4\t5\t6\n"
      "3\t0.016666666666666666\t7\t8\t9\t\t\t\n";
  CHECK(text == expected_head);
  const dh::MarkerSequence r = dh::read_trc(path);
  CHECK(r.labels == s.labels);
  CHECK(r.rate_hz == 120.0);
  CHECK(r.observed == s.observed);
  CHECK(r.positions == s.positions);
  // Labels that would break the layout are refused, and nothing is left behind.
  s.labels[0] = "has\ttab";
  const fs::path refused = output_dir() / "refused.trc";
  fs::remove(refused);
  CHECK_THROWS_AS(dh::write_trc(refused, s), dh::Error);
  CHECK(!fs::exists(refused));
}

TEST_CASE("TRC bad input: bad header") {
  trc_error("", "empty.trc", {"line 1", "truncated"});
  trc_error("Hello\n" + trc_text("mm", kTrcRows).substr(trc_text("mm", kTrcRows).find('\n') + 1), "magic.trc",
            {"line 1", "PathFileType"});
  std::string no_frames = trc_text("mm", kTrcRows);
  no_frames.replace(no_frames.find("NumFrames"), 9, "Frames");
  trc_error(no_frames, "no_numframes.trc", {"line 2", "NumFrames"});
  trc_error(trc_text("inches", kTrcRows), "units.trc", {"line 3", "Units is \"inches\""});
  std::string bad_rate = trc_text("mm", kTrcRows);
  bad_rate.replace(bad_rate.find("60.00"), 5, "fast");
  trc_error(bad_rate, "rate.trc", {"line 3", "DataRate"});
  std::string bad_names = trc_text("mm", kTrcRows);
  bad_names.replace(bad_names.find("Frame#"), 6, "Frame");
  trc_error(bad_names, "names.trc", {"line 4", "Frame#"});
  std::string shifted = trc_text("mm", kTrcRows);
  shifted.replace(shifted.find("\tChin"), 5, "Chin");
  trc_error(shifted, "shifted_names.trc", {"line 4", "fields 3, 6, 9"});
}

TEST_CASE("TRC bad input: counts that disagree with the data") {
  trc_error(trc_text("mm", kTrcRows, 4), "frames.trc", {"line 3", "NumFrames says 4", "3 data rows"});
  trc_error(trc_text("mm", kTrcRows, 3, 3), "markers.trc", {"line 4", "names 2 markers", "says 3"});
  // Absurd counts are refused by comparison with the data before anything is allocated.
  trc_error(trc_text("mm", kTrcRows, 2000000000), "huge.trc", {"NumFrames says 2000000000"});
}

TEST_CASE("TRC bad input: a row with too few fields or an extra value") {
  trc_error(trc_text("mm", "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.1\t1\t2\t3\t4\t5\n3\t0.2\t1\t2\t3\t4\t5\t6\n"), "short.trc",
            {"line 8", "row has 7 fields, expected 8"});
  trc_error(trc_text("mm", "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.1\t1\t2\t3\t4\t5\t6\t7\n3\t0.2\t1\t2\t3\t4\t5\t6\n"),
            "long.trc", {"line 8", "field 9", "expected 8 fields"});
}

TEST_CASE("TRC bad input: non-numeric field") {
  trc_error(trc_text("mm", "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.1\t1\t2\tx3\t4\t5\t6\n3\t0.2\t1\t2\t3\t4\t5\t6\n"),
            "alpha.trc", {"line 8", "field 5 (LipUpper Z)", "\"x3\""});
  trc_error(trc_text("mm", "1\t0\t1\t2\t3\t4\t5\t6\n2\tnoon\t1\t2\t3\t4\t5\t6\n3\t0.2\t1\t2\t3\t4\t5\t6\n"),
            "time.trc", {"line 8", "Time field"});
  trc_error(trc_text("mm", "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.1\t1\t2\t3\t4\t5\t6 7\n3\t0.2\t1\t2\t3\t4\t5\t6\n"),
            "space.trc", {"line 8", "field 8"});
}

TEST_CASE("TRC NaN is missing, Inf is an error") {
  const dh::MarkerSequence s = dh::read_trc(
      save(trc_text("mm", "1\t0\t1\t2\t3\t4\t-nan\t6\n2\t0.1\t1\t2\t3\t4\t5\t6\n3\t0.2\t1\t2\t3\t4\t5\t6\n"), "nan.trc"));
  CHECK(!s.is_observed(0, 1));
  CHECK(s.is_observed(1, 1));
  trc_error(trc_text("mm", "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.1\t1\t2\t3\t4\t5\t6\n3\t0.2\t1\tinf\t3\t4\t5\t6\n"), "inf.trc",
            {"line 9", "field 4 (LipUpper Y)", "infinite"});
  trc_error(trc_text("mm", "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.1\t1\t2\t3\t4\t5\t6\n3\t0.2\t1\t2\t3\t4\t5\t-Infinity\n"),
            "minf.trc", {"line 9", "infinite"});
}

// ---- CSV ------------------------------------------------------------------------------------------------

const std::string kCsv =
    "frame,time,Lip_x,Lip_y,Lip_z,HEAD1_x,HEAD1_y,HEAD1_z\n"
    "1,0.000000,1.5,2,3,10,20,30\n"
    "2,0.008333,,,,11,21,31\n"
    "3,0.016667,NaN,NaN,NaN,12,22,32\n"
    "4,0.025000,4,5,nan,13,23,33\n"
    "5,0.033333,-4.25,5e2,6,14,24,34\n";

TEST_CASE("CSV read: empty or NaN is missing, rate from the time column") {
  const dh::MarkerSequence s = dh::read_marker_csv(save(kCsv, "good.csv"));
  REQUIRE(s.frame_count() == 5);
  CHECK(s.labels == std::vector<std::string>{"Lip", "HEAD1"});
  CHECK(s.rate_hz == 120.0);  // (5 - 1) / 0.033333 = 120.0012, within 0.1 % of 120
  CHECK(s.position(0, 0) == Eigen::Vector3f(1.5f, 2, 3));
  CHECK(s.position(4, 0) == Eigen::Vector3f(-4.25f, 500, 6));
  CHECK(s.position(3, 1) == Eigen::Vector3f(13, 23, 33));
  for (int t = 0; t < 5; ++t) CHECK(s.is_observed(t, 1));
  CHECK(s.is_observed(0, 0));
  CHECK(!s.is_observed(1, 0));
  CHECK(!s.is_observed(2, 0));
  CHECK(!s.is_observed(3, 0));  // one NaN coordinate is enough
  CHECK(s.position(3, 0) == Eigen::Vector3f::Zero());
}

TEST_CASE("CSV read: quotes, CRLF, case-insensitive header, blank lines, a non-integer rate") {
  const std::string text =
      "\"Frame\",\"Time\",\"m1_X\",\"m1_Y\",\"m1_Z\"\r\n"
      "0,0.0,1,2,3\r\n"
      "\r\n"
      "1,0.04,4,5,6\r\n"
      "2,0.08,7,8,9\r\n";
  const dh::MarkerSequence s = dh::read_marker_csv(save(text, "quoted.csv"));
  REQUIRE(s.frame_count() == 3);
  CHECK(s.labels == std::vector<std::string>{"m1"});
  CHECK(s.rate_hz == 25.0);
  CHECK(s.position(2, 0) == Eigen::Vector3f(7, 8, 9));
  const dh::MarkerSequence odd = dh::read_marker_csv(save("frame,time,a_x,a_y,a_z\n1,0,1,2,3\n2,0.3,1,2,3\n", "odd.csv"));
  CHECK(odd.rate_hz == doctest::Approx(1 / 0.3));
  const dh::MarkerSequence one = dh::read_marker_csv(save("frame,time,a_x,a_y,a_z\n1,0,1,2,3\n", "one.csv"));
  CHECK(one.frame_count() == 1);
  CHECK(one.rate_hz == 120.0);
}

TEST_CASE("CSV bad input: bad header") {
  csv_error("", "empty.csv", {"line 1", "empty"});
  csv_error("idx,time,a_x,a_y,a_z\n1,0,1,2,3\n", "first.csv", {"line 1, column 1", "frame,time"});
  csv_error("frame,time,a_x,a_y\n1,0,1,2\n", "columns.csv", {"line 1", "three (x, y, z) per marker"});
  csv_error("frame,time,a_x,b_y,a_z\n1,0,1,2,3\n", "label.csv", {"line 1, column 4", "\"a_y\""});
  csv_error("frame,time,a_x,a_z,a_y\n1,0,1,2,3\n", "order.csv", {"line 1, column 4", "\"a_y\""});
}

TEST_CASE("CSV bad input: a row with too few or too many fields") {
  csv_error("frame,time,a_x,a_y,a_z\n1,0,1,2,3\n2,0.1,1,2\n", "short.csv", {"line 3", "row has 4 fields, expected 5"});
  csv_error("frame,time,a_x,a_y,a_z\n1,0,1,2,3,4\n", "long.csv", {"line 2", "row has 6 fields"});
}

TEST_CASE("CSV bad input: non-numeric field, Inf") {
  csv_error("frame,time,a_x,a_y,a_z\n1,0,1,2,3\n2,0.1,1,two,3\n", "alpha.csv", {"line 3, column 4", "\"two\"", "a_y"});
  csv_error("frame,time,a_x,a_y,a_z\n1,0,1,2,3\n2,0.1,1,2,-inf\n", "inf.csv", {"line 3, column 5", "infinite"});
  csv_error("frame,time,a_x,a_y,a_z\nfirst,0,1,2,3\n", "frame.csv", {"line 2, column 1", "frame is \"first\""});
  csv_error("frame,time,a_x,a_y,a_z\n1,,1,2,3\n", "notime.csv", {"line 2, column 2", "time"});
}

TEST_CASE("CSV bad input: time not increasing or not evenly spaced") {
  csv_error("frame,time,a_x,a_y,a_z\n1,0,1,2,3\n2,0.1,1,2,3\n3,0.1,1,2,3\n", "backwards.csv",
            {"line 4, column 2", "does not increase"});
  csv_error("frame,time,a_x,a_y,a_z\n1,0,1,2,3\n2,0.1,1,2,3\n3,0.3,1,2,3\n4,0.4,1,2,3\n", "gap.csv",
            {"line 4", "not evenly spaced"});
}

TEST_CASE("read_markers picks TRC and CSV by extension") {
  CHECK(dh::read_markers(save(kCsv, "by_ext.CSV")).frame_count() == 5);
  CHECK(dh::read_markers(save(trc_text("mm", kTrcRows), "by_ext.Trc")).frame_count() == 3);
  check_error([](const fs::path& p) { return dh::read_markers(p); }, save(kCsv, "by_ext.txt"),
              {"unknown marker file type", ".c3d, .trc or .csv"});
}
