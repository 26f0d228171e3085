// Faults of `densehead say` and `densehead track`, through the real binary (as tests/dense/test_build_cli.cpp
// and tests/engine/render_cli_test.cpp do for build and render): an output folder where no file can be
// created, a full disk (a file size limit, `ulimit -f`), SIGINT and SIGTERM in the middle of the run. In
// every case the exit status is non-zero, the message says what happened, and the folder holds afterwards
// exactly what an earlier run left there, byte for byte, with no temporary.
//
// The model is a small grid with the 16 viseme labels the bundled tables name and a dense mode set large
// enough (2.8 MB) that, with --embed, a size limit lets the small files through and stops the model: the
// case where writing the outputs one after the other would leave the earlier ones replaced.
#include <doctest/doctest.h>
#include <sys/stat.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "common/atomic_file.h"
#include "common/run_command.h"
#include "formats/dense_model_io.h"

namespace fs = std::filesystem;
using namespace dh;

namespace {

const char* kLabels[] = {"a", "e", "E", "i", "o", "O", "u", "y", "2", "9", "f", "s", "S", "m", "neutral"};

// n × n vertices 1 mm apart, q modes (each a smooth bump), one viseme per label with distinct α.
DenseModel grid_model(int n, int q) {
  DenseModel m;
  const int v = n * n;
  m.mean.positions.resize(v, 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) m.mean.positions.row(y * n + x) << float(x), float(y), 0.0f;
  m.mean.triangles.resize(2 * (n - 1) * (n - 1), 3);
  int t = 0;
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const int a = y * n + x;
      m.mean.triangles.row(t++) << a, a + 1, a + n + 1;
      m.mean.triangles.row(t++) << a, a + n + 1, a + n;
    }
  m.position_modes = Eigen::MatrixXf::Zero(3 * v, q);
  for (int k = 0; k < q; ++k)
    for (int i = 0; i < v; ++i) m.position_modes(3 * i + 2, k) = std::sin(0.1f * float(i % n) * float(k + 1));
  m.sigma = Eigen::VectorXd::Ones(q);
  m.explained_variance = Eigen::VectorXd::Constant(q, 1.0 / q);
  for (int k = 0; k < q; ++k) m.mode_names.push_back("mode" + std::to_string(k + 1));
  int j = 0;
  for (const char* label : kLabels) {
    Eigen::VectorXd alpha = Eigen::VectorXd::Zero(q);
    if (std::string(label) != "neutral") {
      alpha[j % q] = 0.5 + 0.1 * j;
      ++j;
    }
    m.visemes.push_back({label, alpha});
  }
  return m;
}

const fs::path& model_file() {
  static const fs::path path = [] {
    const fs::path p = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "say_track_faults" / "model.glb";
    fs::create_directories(p.parent_path());
    write_dense_model_glb(p, grid_model(120, 6));  // 14 400 vertices, 6 modes: 2.8 MB
    return p;
  }();
  return path;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "say_track_faults" / name;
  fs::remove_all(dir);
  fs::create_directories(dir / "out");
  fs::create_directories(dir / "in");
  return dir;
}

// Names and bytes of every file in `dir`.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) files[e.path().filename().string()] = read_file_bytes(e.path());
  return files;
}

std::string densehead() { return DENSEHEAD_BINARY; }

const char* signal_name(int signal) { return signal == SIGINT ? "SIGINT" : "SIGTERM"; }

std::string say(const fs::path& out, const std::string& text, const fs::path& model = model_file()) {
  return densehead() + " say -q --model " + model.string() + " --lang fr --text '" + text + "' --out " +
         out.string() + " --embed " + out.string() + ".glb";
}

std::string track(const fs::path& phonemes, const fs::path& out) {
  return densehead() + " track -q --model " + model_file().string() + " --phonemes " + phonemes.string() +
         " --out " + out.string() + " --embed " + out.string() + ".glb";
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

// With a file size limit of 200 KiB (SIGXFSZ is ignored, the write fails with EFBIG): exit 1, naming the
// file that did not fit.
void check_full_disk(const std::string& command, const fs::path& too_large) {
  const test::CommandResult r = test::run_command("ulimit -f 400 && " + command);
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("densehead: error: " + too_large.string()) != std::string::npos);
  CHECK(r.output.find("File too large") != std::string::npos);
}

// `command` reads `fifo` (a named pipe made here) as one of its inputs; `signal` comes once it has opened it.
void check_interrupted(const std::string& command, const fs::path& fifo, int signal) {
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const auto r = test::run_command_interrupted_on_open(command, fifo.string(), signal);
  INFO(r.result.output);
  REQUIRE(r.signalled);
  CHECK(r.result.exit_code == 128 + signal);
  CHECK(r.result.output.find(std::string("densehead: interrupted by ") + signal_name(signal)) != std::string::npos);
}

const char* kTimeline = "0.0,0.2,m\n0.2,0.5,a\n0.5,0.6,m\n0.6,0.9,a\n";
const char* kOtherTimeline = "0.0,0.3,u\n0.3,0.5,i\n0.5,1.1,o\n";

}  // namespace

TEST_CASE("say and track: an output folder where no file can be created is a clear error, nothing written") {
  // As root every permission is granted, but nothing can be created in /proc (test_build_cli.cpp does the same).
  const fs::path dir = fresh_dir("unwritable");
  write_text(dir / "in/t.csv", kTimeline);
  const test::CommandResult s = test::run_command(say("/proc/utt", "Bonjour."));
  INFO(s.output);
  CHECK(s.exit_code == 1);
  CHECK(s.output.find("densehead: error: /proc/utt.wav") != std::string::npos);
  CHECK(s.output.find("cannot write") != std::string::npos);
  const test::CommandResult t = test::run_command(track(dir / "in/t.csv", "/proc/t.csv"));
  INFO(t.output);
  CHECK(t.exit_code == 1);
  CHECK(t.output.find("densehead: error: /proc/t.csv") != std::string::npos);
  CHECK(t.output.find("cannot write") != std::string::npos);
  CHECK_FALSE(fs::exists("/proc/utt.wav"));
  CHECK_FALSE(fs::exists("/proc/t.csv"));
}

TEST_CASE("say: a full disk or a signal mid-run leaves the previous outputs as they were") {
  const fs::path dir = fresh_dir("say");
  const fs::path out = dir / "out/utt";
  const test::CommandResult first = test::run_command(say(out, "Bonjour."));
  INFO(first.output);
  REQUIRE(first.exit_code == 0);
  const auto previous = snapshot(dir / "out");
  REQUIRE(previous.size() == 4);  // utt.wav, utt.TextGrid, utt.csv, utt.glb
  // The second run says something else, so every file it would write differs from the first run's.
  const std::string other = "Merci beaucoup, à bientôt.";

  SUBCASE("a file size limit that the WAV, TextGrid and CSV fit in but the model does not") {
    REQUIRE(previous.at("utt.wav").size() < 200 * 1024);
    REQUIRE(previous.at("utt.glb").size() > 400 * 1024);
    check_full_disk(say(out, other), out.string() + ".glb");
  }
  // say prints nothing before it ends and takes well under a second, so the signal comes at a known point
  // instead: the model given as a named pipe holds the run where it reads it (the first thing it reads; the
  // outputs are all written after the speech is made, so any point before that is the same for them).
  for (const int signal : {SIGINT, SIGTERM}) {
    const std::string name = std::string(signal_name(signal)) + " while it reads the model";
    SUBCASE(name.c_str()) { check_interrupted(say(out, other, dir / "in/model.glb"), dir / "in/model.glb", signal); }
  }
  const auto after = snapshot(dir / "out");
  CHECK(after.size() == previous.size());
  CHECK((after == previous));
}

TEST_CASE("track: a full disk or a signal mid-run leaves the previous outputs as they were") {
  const fs::path dir = fresh_dir("track");
  const fs::path out = dir / "out/t.csv";
  write_text(dir / "in/t.csv", kTimeline);
  write_text(dir / "in/other.csv", kOtherTimeline);
  const test::CommandResult first = test::run_command(track(dir / "in/t.csv", out));
  INFO(first.output);
  REQUIRE(first.exit_code == 0);
  const auto previous = snapshot(dir / "out");
  REQUIRE(previous.size() == 2);  // t.csv, t.csv.glb

  SUBCASE("a file size limit that the CSV fits in but the model does not") {
    REQUIRE(previous.at("t.csv").size() < 200 * 1024);
    REQUIRE(previous.at("t.csv.glb").size() > 400 * 1024);
    check_full_disk(track(dir / "in/other.csv", out), out.string() + ".glb");
  }
  // track prints nothing before it ends; it reads the timeline after the model and the viseme table: given
  // as a named pipe, it holds the run there until the signal comes.
  for (const int signal : {SIGINT, SIGTERM}) {
    const std::string name = std::string(signal_name(signal)) + " while it reads the timeline";
    SUBCASE(name.c_str()) { check_interrupted(track(dir / "in/pipe.csv", out), dir / "in/pipe.csv", signal); }
  }
  const auto after = snapshot(dir / "out");
  CHECK(after.size() == previous.size());
  CHECK((after == previous));
}
