// ctest: one-process
// `densehead build` on bad input, run as a user runs it (DENSEHEAD_BINARY): fewer visemes than q + 1, a scan
// that does not overlap the face, an unreadable scan, a missing reference label. Each must fail with a
// non-zero exit and a message naming the file or label, and leave no model.glb (nor report, nor temporary
// file) behind. The inputs are small (a 240-frame capture, three or four scans) so that the cases also stay
// quick in the sanitizer build; they share one synthesized sample (hence one process).
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/run_command.h"
#include "formats/marker_io.h"
#include "formats/mesh_io.h"
#include "synth/sample_dataset.h"

namespace fs = std::filesystem;
using namespace dh;

namespace {

const fs::path& root() {
  static const fs::path r = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "build_cli";
  return r;
}

// A short capture and a few real scans of the sample face, written once.
struct Inputs {
  fs::path markers;
  std::vector<std::pair<std::string, Mesh>> scans;  // label -> scan (scanner coordinates)
};

const Inputs& inputs() {
  static const Inputs in = [] {
    SynthOptions o;
    o.assets_dir = default_assets_dir(fs::path(DENSEHEAD_SOURCE_DIR) / "assets");
    o.capture = "apfel";
    o.frames = 240;
    o.texture_size = 16;
    o.threads = 2;
    const SampleDataset data = synthesize_sample(o);
    Inputs r;
    fs::remove_all(root());
    fs::create_directories(root());
    r.markers = root() / "markers.trc";
    write_trc(r.markers, data.markers);
    for (const auto& s : data.scans)
      if (s.label == "a" || s.label == "i" || s.label == "u" || s.label == "m") r.scans.emplace_back(s.label, s.mesh);
    return r;
  }();
  return in;
}

// A fresh folder with the named scans (and nothing else).
fs::path scan_folder(const std::string& name, const std::vector<std::string>& labels) {
  const Inputs& in = inputs();  // first: it (re)creates root()
  const fs::path dir = root() / name / "scans";
  fs::remove_all(root() / name);
  fs::create_directories(dir);
  for (const auto& [label, mesh] : in.scans)
    for (const auto& l : labels)
      if (l == label) write_ply(dir / (label + ".ply"), mesh);
  return dir;
}

struct Outcome {
  test::CommandResult run;
  std::vector<std::string> left_behind;  // files in the output folder after the run
};

// Runs `densehead build` with model.glb and report.json/.html into an empty output folder.
Outcome build(const std::string& name, const fs::path& scans, const std::string& extra) {
  const fs::path out = root() / name / "out";
  fs::remove_all(out);
  fs::create_directories(out);
  const std::string command = std::string(DENSEHEAD_BINARY) + " build --markers " + inputs().markers.string() +
                              " --scans " + scans.string() + " --out " + (out / "model.glb").string() +
                              " --report " + (out / "report.json").string() + " --report " +
                              (out / "report.html").string() + " --no-leave-one-out " + extra;
  Outcome o{test::run_command(command), {}};
  for (const auto& e : fs::directory_iterator(out)) o.left_behind.push_back(e.path().filename().string());
  INFO("command: " << command);
  INFO("output: " << o.run.output);
  CHECK(o.run.exit_code != 0);
  CHECK(o.left_behind.empty());
  return o;
}

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

}  // namespace

TEST_CASE("build: fewer visemes than q + 1 is an error before any work") {
  const Outcome o = build("few", scan_folder("few", {"a", "i", "u"}), "--modes 7");
  INFO(o.run.output);
  CHECK(contains(o.run.output, "3 viseme scans"));
  CHECK(contains(o.run.output, "need at least 8"));
  CHECK(!contains(o.run.output, "sparse modes:"));  // refused before the sparse stage
}

TEST_CASE("build: a missing reference label names the label and the scans there are") {
  const Outcome o = build("noref", scan_folder("noref", {"a", "i", "u"}), "--modes 2 --reference zz");
  INFO(o.run.output);
  CHECK(contains(o.run.output, "'zz'"));
  CHECK(contains(o.run.output, "a, i, u"));
}

TEST_CASE("build: an unreadable scan names the file") {
  const fs::path dir = scan_folder("unreadable", {"a", "i", "u"});
  {
    std::ofstream bad(dir / "o.ply", std::ios::binary);
    bad << "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nend_header\nxx";
  }
  const Outcome o = build("unreadable", dir, "--modes 2");
  INFO(o.run.output);
  CHECK(contains(o.run.output, (dir / "o.ply").string()));
}

TEST_CASE("build: a scan that does not overlap the face names the scan") {
  const fs::path dir = scan_folder("nooverlap", {"a", "i", "u"});
  // A 300 × 300 mm wavy sheet: a surface, but not this face. Named to sort first: the build reports the
  // first scan (in label order) whose fit fails, and the real scans' fits must not decide this test.
  Mesh sheet;
  const int n = 60;
  sheet.positions.resize(n * n, 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      sheet.positions.row(y * n + x) << 5.0f * x, 5.0f * y, 20.0f * std::sin(0.2f * x) * std::cos(0.15f * y);
  sheet.triangles.resize(2 * (n - 1) * (n - 1), 3);
  for (int y = 0, f = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const int v = y * n + x;
      sheet.triangles.row(f++) << v, v + 1, v + n + 1;
      sheet.triangles.row(f++) << v, v + n + 1, v + n;
    }
  write_ply(dir / "0sheet.ply", sheet);
  const Outcome o = build("nooverlap", dir, "--modes 2");
  INFO(o.run.output);
  CHECK(contains(o.run.output, (dir / "0sheet.ply").string()));
  CHECK(contains(o.run.output, "does not fit"));
}
