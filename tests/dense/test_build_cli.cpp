// ctest: one-process
// `densehead build` run as a user runs it (DENSEHEAD_BINARY). On bad input: fewer visemes than q + 1, a scan
// that does not overlap the face, an unreadable scan, a missing reference label. Each must fail with a
// non-zero exit and a message naming the file or label, and leave no model.glb (nor report, nor temporary
// file) behind. And `build --sparse` (the sparse.json of `densehead sparse`) gives the same model.glb as the
// build that ran the sparse stage itself. The inputs are small (a 240-frame capture, three or four scans) so
// that the cases also stay quick in the sanitizer build; they share one synthesized sample (hence one
// process).
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "common/run_command.h"
#include "formats/marker_io.h"
#include "formats/mesh_io.h"
#include "synth/sample_dataset.h"
#include "synth/sample_truth.h"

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
  Image texture;  // the scans' colour map, with the painted dots (written only where a case asks for it)
  fs::path dataset;  // the dataset's truth/ (sample_truth.h) is in this folder
};

const Inputs& inputs() {
  static const Inputs in = [] {
    SynthOptions o;
    o.assets_dir = default_assets_dir(fs::path(DENSEHEAD_SOURCE_DIR) / "assets");
    o.capture = "apfel";
    o.frames = 1200;  // long enough for a 2-mode model that fits /a/ /i/ /u/ within the 1 mm limit
    o.texture_size = 512;  // the painted dots a few texels across
    o.threads = 2;
    const SampleDataset data = synthesize_sample(o);
    Inputs r;
    fs::remove_all(root());
    fs::create_directories(root());
    r.markers = root() / "markers.trc";
    write_trc(r.markers, data.markers);
    for (const auto& s : data.scans)
      if (s.label == "a" || s.label == "i" || s.label == "u" || s.label == "m") r.scans.emplace_back(s.label, s.mesh);
    r.texture = data.texture.image;
    r.dataset = root() / "dataset";
    write_sample_truth(r.dataset, data);
    return r;
  }();
  return in;
}

// A fresh folder with the named scans (and nothing else); textured: each with its PNG, as synth writes them,
// its rows moved down by `texture_shift` texels (a texture out of register with its geometry).
fs::path scan_folder(const std::string& name, const std::vector<std::string>& labels, bool textured = false,
                     int texture_shift = 0) {
  const Inputs& in = inputs();  // first: it (re)creates root()
  const fs::path dir = root() / name / "scans";
  fs::remove_all(root() / name);
  fs::create_directories(dir);
  for (const auto& [label, mesh] : in.scans)
    for (const auto& l : labels)
      if (l == label) {
        Mesh m = mesh;
        if (textured) m.texture = in.texture, m.texture_name = label + ".png";
        if (texture_shift > 0) {
          const std::size_t row = static_cast<std::size_t>(m.texture.width) * m.texture.channels;
          std::rotate(m.texture.pixels.rbegin(), m.texture.pixels.rbegin() + texture_shift * row, m.texture.pixels.rend());
        }
        write_ply(dir / (label + ".ply"), m);
      }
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
  CHECK(contains(o.run.output, "--modes: "));  // the command names its flag, the library the value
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

namespace {

// An output folder holding a previous run's model.glb and report.json (stand-ins with known bytes).
fs::path folder_with_previous_output(const std::string& name) {
  const fs::path out = root() / name / "out";
  fs::remove_all(out);
  fs::create_directories(out);
  std::ofstream(out / "model.glb") << "previous model";
  std::ofstream(out / "report.json") << "previous report";
  return out;
}

// The folder holds exactly the previous run's two files, unchanged: no partial or temporary file.
void check_previous_output_untouched(const fs::path& out) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"model.glb", "report.json"});
  CHECK(read_file_bytes(out / "model.glb") == "previous model");
  CHECK(read_file_bytes(out / "report.json") == "previous report");
}

std::string build_command(const fs::path& scans, const fs::path& out) {
  return std::string(DENSEHEAD_BINARY) + " build --markers " + inputs().markers.string() + " --scans " +
         scans.string() + " --out " + (out / "model.glb").string() + " --report " +
         (out / "report.json").string() + " --modes 2 --no-leave-one-out";
}

}  // namespace

TEST_CASE("build: an output folder where no file can be created is refused before any work") {
  const fs::path scans = scan_folder("unwritable", {"a", "i", "u"});
  // As root every permission is granted, but nothing can be created in /proc.
  fs::path folder = "/proc";
  if (::geteuid() != 0) {
    folder = root() / "unwritable" / "read-only";
    fs::create_directories(folder);
    fs::permissions(folder, fs::perms::owner_read | fs::perms::owner_exec);
  }
  const test::CommandResult r = test::run_command(std::string(DENSEHEAD_BINARY) + " build --markers " +
                                                  inputs().markers.string() + " --scans " + scans.string() +
                                                  " --out " + (folder / "model.glb").string() + " --modes 2");
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK(contains(r.output, (folder / "model.glb").string() +
                               ": cannot be written: no file can be created in the folder"));
  CHECK(!contains(r.output, "sparse modes:"));  // refused before the sparse stage
  CHECK(!fs::exists(folder / "model.glb"));
  if (folder != "/proc") fs::permissions(folder, fs::perms::owner_all);
}

TEST_CASE("build: a full disk (a file size limit) is a clear error and leaves the previous output") {
  const fs::path scans = scan_folder("full", {"a", "i", "u"});
  const fs::path out = folder_with_previous_output("full");
  // 40 blocks (20 KB in dash's 512-byte blocks, 40 KB in bash's): the model (~1 MB) does not fit.
  const test::CommandResult r = test::run_command("ulimit -f 40 && " + build_command(scans, out));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK(contains(r.output, "densehead: error: " + (out / "model.glb").string()));
  CHECK(contains(r.output, "File too large"));
  check_previous_output_untouched(out);
}

TEST_CASE("build: SIGINT or SIGTERM in the middle of the run stops it and leaves the previous output") {
  const fs::path scans = scan_folder("signal", {"a", "i", "u"});
  struct Case {
    int signal;
    std::string at, message;
  };
  for (const Case& c : {Case{SIGINT, "build: fits:", "interrupted by SIGINT"},
                        Case{SIGTERM, "build: sparse modes:", "interrupted by SIGTERM"}}) {
    const fs::path out = folder_with_previous_output("signal");
    const test::InterruptedResult r =
        test::run_command_interrupted(build_command(scans, out), c.at, c.signal);
    INFO(r.result.output);
    REQUIRE(r.signalled);
    CHECK(r.result.exit_code == 128 + c.signal);
    CHECK(contains(r.result.output, "densehead: " + c.message));
    CHECK(!contains(r.result.output, "wrote "));
    check_previous_output_untouched(out);
  }
}

TEST_CASE("build --sparse: the model built from sparse.json is the model of the build that computed it") {
  // `densehead sparse` writes the sparse stage; `build --sparse` takes it instead of running the stage again:
  // the model.glb must be the same, byte for byte (sparse.json's doubles read back exactly).
  const fs::path scans = scan_folder("from_sparse", {"a", "i", "u"});
  const fs::path dir = root() / "from_sparse";
  auto densehead = [](const std::string& arguments) {
    const std::string command = std::string(DENSEHEAD_BINARY) + " " + arguments;
    const test::CommandResult r = test::run_command(command);
    INFO("command: " << command);
    INFO("output: " << r.output);
    CHECK(r.exit_code == 0);
    return r;
  };
  const std::string markers = inputs().markers.string();
  densehead("sparse -q --modes 2 --markers " + markers + " --out " + (dir / "sparse.json").string());
  densehead("build -q --no-leave-one-out --modes 2 --markers " + markers + " --scans " + scans.string() +
            " --out " + (dir / "computed.glb").string());
  densehead("build -q --no-leave-one-out --sparse " + (dir / "sparse.json").string() + " --scans " +
            scans.string() + " --out " + (dir / "reused.glb").string());
  const std::string computed = read_file_bytes(dir / "computed.glb"),
                    reused = read_file_bytes(dir / "reused.glb");
  CHECK(!computed.empty());
  CHECK(computed == reused);
  // Both inputs, or neither, is refused before any work.
  const test::CommandResult both =
      test::run_command(std::string(DENSEHEAD_BINARY) + " build --markers " + markers + " --sparse " +
                        (dir / "sparse.json").string() + " --scans " + scans.string() + " --out " +
                        (dir / "both.glb").string());
  CHECK(both.exit_code != 0);
  const test::CommandResult neither =
      test::run_command(std::string(DENSEHEAD_BINARY) + " build --scans " + scans.string() + " --out " +
                        (dir / "neither.glb").string());
  CHECK(neither.exit_code == 1);
  CHECK(contains(neither.output, "--markers (a capture) or --sparse"));
}

TEST_CASE(
    "build: the painted dots in the scans' textures give their coefficients and leave the model's texture, "
    "the lip band and the skin past the solved region are looked for from the first model, the matched "
    "points slide, by the normals and by the texture, and --no-marker-dots, --keep-marker-paint, "
    "--no-second-pass, --no-normal-slide, --no-texture-slide turn each off, and --keep-uncorrelated keeps "
    "every entry") {
  const fs::path scans = scan_folder("marker_dots", {"a", "i", "u", "m"}, true);
  const fs::path dir = root() / "marker_dots";
  auto build_with = [&](const std::string& name, const std::string& extra) {
    const std::string command = std::string(DENSEHEAD_BINARY) + " build --no-leave-one-out --no-head-parts --modes 2 --markers " +
                                inputs().markers.string() + " --scans " + scans.string() + " --out " +
                                (dir / (name + ".glb")).string() + " --report " + (dir / (name + ".json")).string() + extra;
    const test::CommandResult r = test::run_command(command);
    INFO("command: " << command);
    INFO("output: " << r.output);
    CHECK(r.exit_code == 0);
    std::ifstream f(dir / (name + ".json"));
    return std::make_pair(r.output, nlohmann::json::parse(f));
  };
  const auto [with_output, with] = build_with("dots", "");
  const auto [without_output, without] =
      build_with("no_dots",
                 " --no-marker-dots --keep-marker-paint --no-second-pass --no-normal-slide --no-texture-slide"
                 " --no-unfold");
  const auto [keep_output, keep] = build_with("keep_uncorrelated", " --keep-uncorrelated");
  CHECK(contains(with_output, "marker dots: α from the painted dots on 4 of 4 scans"));
  CHECK_FALSE(contains(without_output, "marker dots:"));
  // The second pass (first_model_entries.h): the lip band's vertices look for their skin in the 3 other scans.
  // Here 866 of 2682 are found: with 2 modes from 4 scans the first model lies further from the rounded
  // /u/ than the 4 mm it looks (the sample's 7 modes from 15 scans: 94 %).
  const auto& band = with["dense"]["lip_band"];
  INFO("lip band: " << band.dump());
  CHECK(band["vertices"].get<int>() > 100);
  CHECK(band["entries_sought"].get<long>() >= 3L * 100);
  CHECK(band["entries_from_first_model"].get<long>() > band["entries_sought"].get<long>() / 4);
  CHECK(band["entries_from_first_model"].get<long>() <= band["entries_sought"].get<long>());
  // … and so does the skin past the first model's solved region, its reach 2 mm.
  const auto& skin = with["dense"]["past_solved"];
  INFO("past the solved region: " << skin.dump());
  CHECK(skin["vertices"].get<int>() > 100);
  CHECK(skin["entries_sought"].get<long>() == 3L * skin["vertices"].get<long>());
  CHECK(skin["entries_from_first_model"].get<long>() > skin["entries_sought"].get<long>() / 3);
  CHECK(skin["entries_from_first_model"].get<long>() <= skin["entries_sought"].get<long>());
  CHECK(contains(with_output, "second pass from the first model: lip band "));
  CHECK(contains(with_output, "the kept ones slid towards the expected normal by at most 0."));
  CHECK(contains(without_output, "slid towards the expected normal by at most 0.00 mm"));
  CHECK(contains(with_output, ", past the solved region "));
  CHECK(contains(with_output, "slid to where the scan's texture matches the reference's"));
  CHECK_FALSE(contains(without_output, "texture slide:"));
  for (const char* set : {"lip_band", "past_solved"}) {
    CHECK(without["dense"][set]["entries_sought"].get<long>() == 0);
    CHECK(without["dense"][set]["entries_from_first_model"].get<long>() == 0);
  }
  CHECK_FALSE(contains(without_output, "second pass"));
  // The modes smoothed where the visemes' α fold the skin (unfold.h): fewer folds after than before;
  // with the flag, not at all.
  const auto& unfold = with["dense"]["unfold"];
  INFO("unfold: " << unfold.dump());
  CHECK(unfold["rounds"].get<int>() > 0);
  CHECK(unfold["folded_after"].get<long>() < unfold["folded_before"].get<long>());
  CHECK(contains(with_output, "the modes smoothed where they fold the skin: "));
  CHECK(with["dense"]["unfold_mean"]["folded_after"].get<long>() <
        with["dense"]["unfold_mean"]["folded_before"].get<long>());
  CHECK(without["dense"]["unfold"]["rounds"].get<int>() == 0);
  CHECK(without["dense"]["unfold_mean"]["vertex_updates"].get<long>() == 0);
  CHECK(without["dense"]["unfold"]["vertex_updates"].get<long>() == 0);
  CHECK_FALSE(contains(without_output, "the modes smoothed where they fold"));
  // The model's texture: the dots filled with skin, or kept.
  CHECK(with["marker_paint_removal"]["dots"].get<int>() >= 200);
  CHECK(contains(with_output, "painted dots filled with the skin around them"));
  CHECK(without["marker_paint_removal"]["dots"].get<int>() == 0);
  double largest_change = 0;
  long left_out = 0;
  for (size_t i = 0; i < with["visemes"].size(); ++i) {
    const auto& v = with["visemes"][i];
    INFO("viseme " << v["label"].get<std::string>());
    CHECK(v["marker_dots"]["used"].get<bool>());
    // Of 209: 124-200 with these 2 modes (a rounded /u/ is 3 mm and more from them at many markers; the
    // sample's 7 modes match 185-197), their dots 0.3-1.5 mm from the modes' best fit.
    CHECK(v["marker_dots"]["matched"].get<int>() >= 110);
    CHECK(v["marker_dots"]["rms_mm"].get<double>() < 1.8);
    const auto& w = without["visemes"][i];
    // The transfer's matched points slid along the scan towards where it faces the expected way
    // (normal_slide.h): a fraction of a millimetre, none with the flag (the reference has no hits of its own).
    const double slid = v["transfer_slide_rms_mm"].get<double>();
    if (v["label"] != "a") {
      CHECK(slid > 0.01);
      CHECK(slid < 1.0);
    }
    CHECK(w["transfer_slide_rms_mm"].get<double>() == 0);
    // … and to where the scan's texture matches the reference's (texture_slide.h): most entries, by a
    // fraction of a millimetre to a millimetre, their patches correlating better; none with the flag.
    const auto& texture = v["texture_slide"];
    INFO("texture slide: " << texture.dump());
    // The folds of the model's face at the viseme (folded_triangles.h): a small share of its triangles (the
    // bench's 13 k build: 21 to 278 of ~21 000).
    CHECK(v["folded_triangles"].get<long>() < v["triangles"].get<long>() / 20);
    if (v["label"] != "a") {
      CHECK(texture["slid"].get<long>() > texture["looked_at"].get<long>() / 2);
      CHECK(texture["rms_mm"].get<double>() > 0.05);
      CHECK(texture["rms_mm"].get<double>() < 1.5);
      CHECK(texture["correlation_after"].get<double>() > texture["correlation_before"].get<double>());
      // A few left out, their patches correlating nowhere (0.6 % of the entries looked at in `densehead
      // demo`).
      CHECK(texture["left_out"].get<long>() < texture["looked_at"].get<long>() / 10);
      CHECK(texture["slid"].get<long>() + texture["left_out"].get<long>() <=
            texture["looked_at"].get<long>());
    } else {
      CHECK(texture["looked_at"].get<long>() == 0);
      CHECK(texture["left_out"].get<long>() == 0);
    }
    CHECK(w["texture_slide"]["slid"].get<long>() == 0);
    CHECK(w["texture_slide"]["left_out"].get<long>() == 0);
    // --keep-uncorrelated: the slide as before, nothing left out.
    const auto& kept = keep["visemes"][i]["texture_slide"];
    CHECK(kept["left_out"].get<long>() == 0);
    if (v["label"] != "a") CHECK(kept["slid"].get<long>() > kept["looked_at"].get<long>() / 2);
    left_out += texture["left_out"].get<long>();
    CHECK_FALSE(w["marker_dots"]["used"].get<bool>());
    CHECK(w["alpha"] == w["marker_dots"]["surface_fit_alpha"]);
    for (size_t k = 0; k < v["alpha"].size(); ++k)
      largest_change = std::max(largest_change, std::abs(v["alpha"][k].get<double>() - w["alpha"][k].get<double>()));
  }
  CHECK(largest_change > 0.1);  // mm of mode coefficient: the dots moved some viseme's α
  // By default some entries are left out here, and the build says so; with the flag it says nothing of it.
  std::printf("build, 4 scans, 2 modes: %ld entries left out for their texture\n", left_out);
  CHECK(left_out > 0);
  CHECK(contains(with_output, "left out (their texture matches the reference's nowhere)"));
  CHECK_FALSE(contains(keep_output, "left out (their texture"));
}

TEST_CASE("build: painted dots out of register with their scan are not used, and the build says so") {
  // The texture 12 texels (~6 mm on this 512² map) out of register: the dots are found, but not where the
  // markers are.
  const fs::path scans = scan_folder("shifted_dots", {"a", "i", "u", "m"}, true, 12);
  const fs::path out = root() / "shifted_dots" / "model.glb";
  const test::CommandResult r = test::run_command(std::string(DENSEHEAD_BINARY) +
                                                  " build --no-leave-one-out --no-head-parts --modes 2 --markers " +
                                                  inputs().markers.string() + " --scans " + scans.string() +
                                                  " --out " + out.string());
  INFO("output: " << r.output);
  CHECK(r.exit_code == 0);
  CHECK(contains(r.output, "marker dots: none used, the dots found on 4 scans do not match the markers"));
  CHECK(contains(r.output, "build: warning: " + (scans / "a.ply").string() + ": "));
  CHECK(contains(r.output, "painted dots found in its texture, but only"));
}

TEST_CASE("build --truth: the model measured against the dataset's truth at the same physical points, and a truth that is not the scans' refused before any work") {
  const fs::path scans = scan_folder("truth", {"a", "i", "u", "m"});
  const fs::path dir = root() / "truth";
  const std::string command = std::string(DENSEHEAD_BINARY) + " build --no-head-parts --modes 2 --markers " +
                              inputs().markers.string() + " --scans " + scans.string() + " --out " +
                              (dir / "model.glb").string() + " --report " + (dir / "report.json").string() +
                              " --report " + (dir / "report.html").string() + " --truth " +
                              (inputs().dataset / "truth").string();
  const test::CommandResult r = test::run_command(command);
  INFO("command: " << command);
  INFO("output: " << r.output);
  REQUIRE(r.exit_code == 0);
  std::ifstream f(dir / "report.json");
  const nlohmann::json truth = nlohmann::json::parse(f)["truth"];
  INFO("truth: " << truth.dump());
  REQUIRE(truth["visemes"].size() == 4);
  std::vector<std::string> labels;
  for (const auto& v : truth["visemes"]) labels.push_back(v["label"].get<std::string>());
  CHECK(labels == std::vector<std::string>{"a", "i", "m", "u"});
  const int vertices = truth["vertices"].get<int>(), moving = truth["moving_vertices"].get<int>();
  CHECK(vertices > 5000);
  CHECK(moving > 500);
  CHECK(moving < vertices);
  const auto& m = truth["moving"];
  CHECK(m["entries"].get<long>() == 4L * moving);
  // 2 modes do not span these 4 visemes (both floors 4.4 mm): the moving region is 5.0 mm off (the sample's
  // 7 modes from 15 scans: 0.84 mm, 2.2x its perfect-transfer floor).
  const double rms = m["rms_mm"].get<double>();
  CHECK(rms > 0.3);
  CHECK(rms < 8.0);
  CHECK(m["p95_mm"].get<double>() > rms);
  CHECK(std::hypot(m["along_normal_mm"].get<double>(), m["sliding_mm"].get<double>()) == doctest::Approx(rms));
  // The floors: a perfect transfer's points keep the scans' noise, the true places have none.
  const double transfer_floor = truth["perfect_transfer_floor_mm"].get<double>();
  CHECK(transfer_floor > 0.05);
  CHECK(transfer_floor < rms);
  CHECK(truth["floor_from_true_places_mm"].get<double>() < transfer_floor);
  CHECK(truth["ratio_to_perfect_transfer_floor"].get<double>() == doctest::Approx(rms / transfer_floor));
  CHECK(truth["frame_fit_rms_mm"].get<double>() < 0.5);  // the rigid markers' fit: their noise
  // Each viseme left out of a model of the 3 others (3 coefficients from 3 visemes): measured over the
  // moving vertices those models solved, fewer than the full model's (every entry of a vertex needed), so
  // not the same set as `rms` (4.1 against 4.9 mm here).
  const auto& held = truth["held_out_moving"];
  CHECK(held["rms_mm"].get<double>() > 0.3);
  CHECK(held["rms_mm"].get<double>() < 8.0);
  CHECK(held["entries"].get<long>() > 0);
  CHECK(held["entries"].get<long>() < m["entries"].get<long>());
  // The shading: the moving triangles' normals against the truth's, a few to tens of degrees (the scans'
  // noise tilts their small triangles; 2 modes miss much of the motion), each viseme's in its row.
  const double angle = truth["moving_normal_angle_deg"].get<double>();
  CHECK(angle > 1.0);
  CHECK(angle < 90.0);
  CHECK(truth["perfect_transfer_floor_normal_angle_deg"].get<double>() > 0.0);
  for (const auto& v : truth["visemes"]) CHECK(v["moving_normal_angle_deg"].get<double>() > 0.0);
  CHECK(contains(r.output, "truth ("));
  CHECK(contains(r.output, "perfect-transfer floor"));
  CHECK(contains(r.output, "truth, the shading: the moving region's triangle normals"));
  std::ifstream html(dir / "report.html");
  CHECK(contains(std::string(std::istreambuf_iterator<char>(html), {}), "Against the truth"));

  // No truth there: the message names the folder, and nothing is written.
  const Outcome none = build("truth_none", scans, "--truth " + (root() / "nowhere").string());
  CHECK(contains(none.run.output, (root() / "nowhere").string()));
  // A scan moved in its scanner's frame is no longer the truth's scan: refused, naming the file, before the build.
  std::vector<std::pair<std::string, Mesh>> moved = inputs().scans;
  const fs::path moved_scans = root() / "truth_moved" / "scans";
  fs::remove_all(root() / "truth_moved");
  fs::create_directories(moved_scans);
  for (auto& [label, mesh] : moved) {
    if (label == "i") mesh.positions.col(0).array() += 20.0f;
    write_ply(moved_scans / (label + ".ply"), mesh);
  }
  const Outcome other = build("truth_moved", moved_scans, "--truth " + inputs().dataset.string());
  CHECK(contains(other.run.output, "i.ply"));
  CHECK(contains(other.run.output, "not this dataset's scan"));
  CHECK_FALSE(contains(other.run.output, "scan fits"));
}
