// `densehead render` as a user meets it (through DENSEHEAD_BINARY, validation on): frames, formats,
// ranges, mode sheet, video, and bad input (no morph targets, wrong track width, unwritable folder).
#include <doctest/doctest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/external_tool.h"
#include "common/run_command.h"
#include "engine_test_support.h"
#include "formats/dense_model_io.h"
#include "formats/exr_io.h"
#include "formats/mesh_io.h"

using namespace dh;
namespace fs = std::filesystem;

namespace {

using Run = dh::test::CommandResult;

Run densehead(const std::string& arguments) {
  return dh::test::run_command(std::string(DENSEHEAD_BINARY) + " " + arguments);
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "engine_cli" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_model(const fs::path& path, const DenseModel& model) {
  write_dense_model_glb(path, model);
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

const char* kTrack =
    "time,jaw,smile,pucker\n"
    "0.0,0,0,0\n"
    "0.1,1,0,0.5\n"
    "0.2,0,1,0\n";

std::vector<std::string> files_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

TEST_CASE("render: EXR frames resampled with --fps carry the interpolated coefficients") {
  const fs::path dir = fresh_dir("exr");
  write_model(dir / "model.glb", test::make_test_face(24, 30));
  write_text(dir / "track.csv", kTrack);
  const Run run = densehead("render --validate --model " + (dir / "model.glb").string() + " --track " +
                            (dir / "track.csv").string() + " --out " + (dir / "frames").string() +
                            " --width 64 --height 48 --fps 20");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  CHECK(run.output.find("validation") == std::string::npos);
  // 0.0 .. 0.2 s at 20 frames/s: 5 frames.
  CHECK(files_in(dir / "frames") == std::vector<std::string>{"frame_00000.exr", "frame_00001.exr", "frame_00002.exr",
                                                             "frame_00003.exr", "frame_00004.exr"});
  const ExrFrame f1 = read_exr(dir / "frames/frame_00001.exr");  // t = 0.05: halfway between rows 1 and 2
  CHECK(f1.width == 64);
  CHECK(f1.height == 48);
  CHECK(f1.frame_index == 1);
  CHECK(f1.time == doctest::Approx(0.05));
  REQUIRE(f1.coefficients.size() == 3);
  CHECK(f1.coefficients[0] == doctest::Approx(0.5f));
  CHECK(f1.coefficients[2] == doctest::Approx(0.25f));
  CHECK(f1.fps == doctest::Approx(20.0));
}

TEST_CASE("render: --exr-compression piz writes PIZ frames with the same pixels as the default ZIP") {
  const fs::path dir = fresh_dir("exr_piz");
  write_model(dir / "model.glb", test::make_test_face(24, 30));
  write_text(dir / "track.csv", kTrack);
  const std::string common = "render --model " + (dir / "model.glb").string() + " --track " +
                             (dir / "track.csv").string() + " --width 64 --height 48 --frames 1:2 --threads 2 --out ";
  const Run zip = densehead(common + (dir / "zip").string());
  const Run piz = densehead(common + (dir / "piz").string() + " --exr-compression piz");
  INFO(zip.output << piz.output);
  REQUIRE(zip.exit_code == 0);
  REQUIRE(piz.exit_code == 0);
  const Run header = dh::test::run_command("exrheader " + (dir / "piz/frame_00001.exr").string());
  CHECK(header.output.find("compression (type compression): piz") != std::string::npos);
  const ExrFrame a = read_exr(dir / "zip/frame_00001.exr"), b = read_exr(dir / "piz/frame_00001.exr");
  CHECK(a.rgba == b.rgba);
  CHECK(a.normal == b.normal);
  const Run bad = densehead(common + (dir / "bad").string() + " --exr-compression lzw");
  CHECK(bad.exit_code != 0);
  CHECK(bad.output.find("--exr-compression") != std::string::npos);
  CHECK(!fs::exists(dir / "bad"));
}

TEST_CASE("render: PNG frames of a range and a mode sheet") {
  const fs::path dir = fresh_dir("png");
  write_model(dir / "model.glb", test::make_test_face(24, 30));
  write_text(dir / "track.csv", kTrack);
  const Run run = densehead("render --validate -q --model " + (dir / "model.glb").string() + " --track " +
                            (dir / "track.csv").string() + " --out " + (dir / "frames").string() +
                            " --width 40 --height 40 --format png --frames 1:3 --camera three-quarter");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  CHECK(files_in(dir / "frames") == std::vector<std::string>{"frame_00001.png", "frame_00002.png"});
  const Image png = read_image(dir / "frames/frame_00001.png");
  CHECK(png.width == 40);
  // Again into the same folder, one frame: the earlier run's second frame is left, and said to be.
  const Run again = densehead("render -q --model " + (dir / "model.glb").string() + " --track " +
                              (dir / "track.csv").string() + " --out " + (dir / "frames").string() +
                              " --width 40 --height 40 --format png --frames 1:2");
  INFO(again.output);
  REQUIRE(again.exit_code == 0);
  CHECK(again.output.find("warning: " + (dir / "frames").string() +
                          ": 1 frame files from an earlier run are still there (frame_00002.png") !=
        std::string::npos);

  const Run sheet = densehead("render --validate -q --model " + (dir / "model.glb").string() + " --mode-sheet " +
                              (dir / "modes.png").string() + " --cell 48");
  INFO(sheet.output);
  REQUIRE(sheet.exit_code == 0);
  const Image modes = read_image(dir / "modes.png");
  CHECK(modes.width == 3 * 48 + 4 * 4);   // one column per mode
  CHECK(modes.height == 3 * 48 + 4 * 4);  // −3σ, mean, +3σ
  // What the cells show: the mean row is the same face in every column; each mode's −3σ and +3σ cells differ
  // from it (the test face's modes each move it).
  REQUIRE(modes.channels == 3);
  auto cell_difference = [&](int row_a, int col_a, int row_b, int col_b) {
    long sum = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48 * 3; ++x) {
        auto at = [&](int row, int col) {
          const int x0 = 4 + col * 52, y0 = 4 + row * 52;
          return int(modes.pixels[(size_t(y0 + y) * modes.width + x0) * 3 + x]);
        };
        sum += std::abs(at(row_a, col_a) - at(row_b, col_b));
      }
    return sum;
  };
  for (int k = 0; k < 3; ++k) {
    CAPTURE(k);
    CHECK(cell_difference(1, k, 1, 0) == 0);
    CHECK(cell_difference(0, k, 1, k) > 1000);
    CHECK(cell_difference(2, k, 1, k) > 1000);
  }
}

TEST_CASE("render: an MP4 with audio through ffmpeg and no temporary frames left") {
  dh::test::require_command("ffmpeg", "ffmpeg");
  const fs::path dir = fresh_dir("video");
  write_model(dir / "model.glb", test::make_test_face(24, 30));
  write_text(dir / "track.csv", kTrack);
  // Real speech (Montreal Forced Aligner test data, 16 kHz mono): the first 2 s of cold_corpus3.wav.
  const fs::path wav = fs::path(DENSEHEAD_TEST_DATA_DIR) / "mfa-english/cold_corpus3_first2s.wav";
  REQUIRE_MESSAGE(fs::exists(wav), "test data missing: " << wav);
  const Run run = densehead("render --validate -q --model " + (dir / "model.glb").string() + " --track " +
                            (dir / "track.csv").string() + " --video " + (dir / "out.mp4").string() +
                            " --width 48 --height 32 --fps 30 --audio '" + wav.string() + "'");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  CHECK(fs::file_size(dir / "out.mp4") > 1000);
  // The MP4 carries a video and an audio stream (ffprobe comes with ffmpeg).
  const Run streams = dh::test::run_command("ffprobe -v error -show_entries stream=codec_type -of csv=p=0 " +
                                            (dir / "out.mp4").string());
  INFO(streams.output);
  CHECK(streams.output.find("video") != std::string::npos);
  CHECK(streams.output.find("audio") != std::string::npos);
  for (const auto& name : files_in(dir)) CHECK(name.find(".frames-") == std::string::npos);
  for (const auto& name : files_in(dir)) CHECK(name.find(".tmp") == std::string::npos);
}

TEST_CASE("render: bad input gives a clear error and writes nothing") {
  const fs::path dir = fresh_dir("bad");
  DenseModel model = test::make_test_face(12, 12);
  write_model(dir / "model.glb", model);
  // A real glTF head scan without morph targets (our writer refuses to write such a model.glb).
  const fs::path rigid = fs::path(DENSEHEAD_TEST_DATA_DIR) / "leeperrysmith/LeePerrySmith.glb";
  write_text(dir / "track.csv", kTrack);
  write_text(dir / "narrow.csv", "time,jaw,smile\n0,0,0\n");
  write_text(dir / "a_file", "x");
  const std::string common = " --width 32 --height 32 --out " + (dir / "frames").string();

  SUBCASE("a model without morph targets") {
    const Run r = densehead("render --model " + rigid.string() + " --track " + (dir / "track.csv").string() + common);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("LeePerrySmith.glb") != std::string::npos);
    CHECK(r.output.find("no morph targets") != std::string::npos);
  }
  SUBCASE("a track whose column count differs from the mode count") {
    const Run r = densehead("render --model " + (dir / "model.glb").string() + " --track " + (dir / "narrow.csv").string() + common);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("narrow.csv: at line 1: the track has 2 coefficient column(s) but the model has 3") != std::string::npos);
  }
  SUBCASE("an output folder that cannot be created") {
    const Run r = densehead("render --model " + (dir / "model.glb").string() + " --track " + (dir / "track.csv").string() +
                            " --width 32 --height 32 --out " + (dir / "a_file/frames").string());
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("cannot create the output folder") != std::string::npos);
  }
  SUBCASE("a camera view that does not exist: refused before the output folder is made") {
    const Run r = densehead("render --model " + (dir / "model.glb").string() + " --track " +
                            (dir / "track.csv").string() + common + " --camera side");
    CHECK(r.exit_code == 1);
    CHECK(r.output.find(
              "--camera: expected a camera view (front, three-quarter, profile or mouth), got 'side'") !=
          std::string::npos);
  }
  SUBCASE("audio that is not audio, or a truncated WAV: refused before a frame is rendered") {
    // The WAV's header promises more samples than the file holds (the real test recording, cut).
    const std::string wav =
        read_file_bytes(fs::path(DENSEHEAD_TEST_DATA_DIR) / "mfa-english/cold_corpus3_first2s.wav");
    write_text(dir / "cut.wav", wav.substr(0, wav.size() / 3));
    for (const fs::path& audio : {dir / "model.glb", dir / "cut.wav"}) {
      CAPTURE(audio);
      const Run r = densehead("render --model " + (dir / "model.glb").string() + " --track " +
                              (dir / "track.csv").string() + " --width 32 --height 32 --video " +
                              (dir / "v.mp4").string() + " --audio " + audio.string());
      CHECK(r.exit_code == 1);
      CHECK(r.output.find(audio.string() + ": ") != std::string::npos);
      CHECK(r.output.find("rendered") == std::string::npos);
    }
    fs::remove(dir / "cut.wav");
  }
  SUBCASE("an output whose name says another format") {
    for (const std::string& option : {std::string(" --video ") + (dir / "v.avi").string(),
                                      std::string(" --mode-sheet ") + (dir / "m.jpg").string()}) {
      const Run r = densehead("render --model " + (dir / "model.glb").string() + option);
      CHECK(r.exit_code == 1);
      CHECK(r.output.find("expected a file name ending in") != std::string::npos);
    }
  }
  SUBCASE("a mode sheet into a missing folder") {
    const Run r = densehead("render --model " + (dir / "model.glb").string() + " --mode-sheet " + (dir / "nope/m.png").string());
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("does not exist") != std::string::npos);
  }
  CHECK_FALSE(fs::exists(dir / "frames"));
  CHECK(files_in(dir) == std::vector<std::string>{"a_file", "model.glb", "narrow.csv", "track.csv"});
}

namespace {

// Names and bytes of every file under `dir` (hidden staging folders included).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    files[fs::relative(e.path(), dir).string()] =
        e.is_regular_file() ? read_file_bytes(e.path()) : "<folder>";
  return files;
}

}  // namespace

TEST_CASE("render: a full disk or SIGTERM mid-run leaves the previous frames as they were") {
  const fs::path dir = fresh_dir("faults");
  write_model(dir / "model.glb", test::make_test_face(12, 12));
  write_text(dir / "track.csv", kTrack);
  // 0.2 s at 100 frames/s: 21 frames, progress every 10.
  const std::string render = std::string(DENSEHEAD_BINARY) + " render --model " +
                             (dir / "model.glb").string() + " --width 64 --height 48 --fps 100 --out " +
                             (dir / "frames").string() + " --track ";
  const Run first = dh::test::run_command(render + (dir / "track.csv").string());
  INFO(first.output);
  REQUIRE(first.exit_code == 0);
  const auto previous = snapshot(dir / "frames");
  REQUIRE(previous.size() == 21);
  // The second run would write other pictures (other coefficients) under the same names.
  write_text(dir / "other.csv", "time,jaw,smile,pucker\n0.0,1,1,1\n0.1,0,1,0.5\n0.2,1,0,0\n");

  SUBCASE("a file size limit (ulimit -f): a clear error") {
    const Run r = dh::test::run_command("ulimit -f 4 && " + render + (dir / "other.csv").string());
    INFO(r.output);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("densehead: error: " + (dir / "frames").string()) != std::string::npos);
    CHECK(r.output.find("File too large") != std::string::npos);
  }
  SUBCASE("SIGTERM after 10 frames") {
    const auto r = dh::test::run_command_interrupted(render + (dir / "other.csv").string(),
                                                     "render: frame 10/", SIGTERM);
    INFO(r.result.output);
    REQUIRE(r.signalled);
    CHECK(r.result.exit_code == 128 + SIGTERM);
    CHECK(r.result.output.find("densehead: interrupted by SIGTERM") != std::string::npos);
  }
  SUBCASE("SIGINT after 10 frames") {
    const auto r =
        dh::test::run_command_interrupted(render + (dir / "other.csv").string(), "render: frame 10/", SIGINT);
    INFO(r.result.output);
    REQUIRE(r.signalled);
    CHECK(r.result.exit_code == 128 + SIGINT);
    CHECK(r.result.output.find("densehead: interrupted by SIGINT") != std::string::npos);
  }
  // The same files with the same bytes: no frame of the second run, no staging folder, no temporary.
  const auto after = snapshot(dir / "frames");
  CHECK(after.size() == previous.size());
  CHECK((after == previous));
}
