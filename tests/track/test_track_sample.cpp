// ctest: one-process
// Tracks from phoneme timelines on the sample model (a short synthesized capture + the 15 scans, built in
// process once): bilabials close the lips, rounded vowels round the consonant before them, the track is
// continuous, an isolated long vowel reaches its viseme, unknown symbols are counted; and `densehead track`
// as a user runs it (a real MFA TextGrid, every bad input: exit 1, a message naming the file and line, no
// output). The lip vertex pair is chosen from the truth: the model vertices whose true neutral locations are
// nearest the ICT inner-lip midpoints (iBUG-68 points 62 and 66); the test prints their indices.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/external_tool.h"
#include "common/run_command.h"
#include "dense/build_model.h"
#include "formats/dense_model_io.h"
#include "formats/marker_io.h"
#include "formats/phoneme_io.h"
#include "synth/marker_layout.h"
#include "synth/sample_dataset.h"
#include "track/coarticulation.h"
#include "track/marker_track.h"
#include "track/track_csv.h"
#include "track/viseme_table.h"

namespace fs = std::filesystem;
using namespace dh;

namespace {

fs::path root() {
  return fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "track_sample";
}
fs::path assets() {
  return fs::path(DENSEHEAD_SOURCE_DIR) / "assets";
}

struct Fixture {
  DenseModel model;
  fs::path model_file;
  int upper = -1, lower = -1;        // inner-lip midpoints (model vertices)
  int corner_l = -1, corner_r = -1;  // inner mouth corners
  // How far apart the pair truly is in the /m/ scan (mm): closed lips still leave the two points apart,
  // as the lips meet a little in front of them.
  double true_closed_distance = 0;
};

int nearest_vertex(const SynthScan& reference, const FaceBasis& face, int ict_vertex) {
  const Eigen::Vector3f target = face.neutral.row(ict_vertex).transpose();
  int best = -1;
  float best_d = 1e30f;
  for (int v = 0; v < static_cast<int>(reference.location_triangles.size()); ++v) {
    const float d = (face.surface_point(face.neutral, reference.location_triangles[size_t(v)],
                                        reference.location_barycentrics.row(v).transpose()) -
                     target)
                        .norm();
    if (d < best_d) best_d = d, best = v;
  }
  std::printf("  model vertex %d: true neutral location %.2f mm from ICT vertex %d\n", best, best_d,
              ict_vertex);
  return best;
}

const Fixture& fixture() {
  static const Fixture f = [] {
    SynthOptions o;
    o.assets_dir = default_assets_dir(assets());
    o.capture = "apfel";
    o.frames = 1200;
    o.texture_size = 512;  // the painted dots show (the build fits each scan to them, as on the sample)
    o.threads = 2;
    const SampleDataset data = synthesize_sample(o);
    std::vector<LabelledScan> scans;
    for (const auto& s : data.scans) {
      scans.push_back({s.label, s.label + ".ply", s.mesh});
      scans.back().mesh.texture = data.texture.image;  // as write_sample pairs each scan with its PNG
    }
    BuildOptions b;
    b.leave_one_out = false;
    const BuildResult build = build_dense_model(data.markers, scans, b);
    Fixture r;
    r.model = build.model;
    const SynthScan& reference = data.scans[size_t(build.reference)];
    const LipLandmarks& lm = ict_lip_landmarks();
    r.upper = nearest_vertex(reference, data.face, lm.inner_upper_mid);
    r.lower = nearest_vertex(reference, data.face, lm.inner_lower_mid);
    r.corner_l = nearest_vertex(reference, data.face, lm.inner_corner_left);
    r.corner_r = nearest_vertex(reference, data.face, lm.inner_corner_right);
    for (const SynthScan& scan : data.scans) {
      if (scan.label != "m") continue;
      const RowMatrixX3f x = data.face.deformed(scan.weights);
      const auto at = [&](int v) {
        return data.face.surface_point(x, reference.location_triangles[size_t(v)],
                                       reference.location_barycentrics.row(v).transpose());
      };
      r.true_closed_distance = (at(r.upper) - at(r.lower)).norm();
    }
    std::printf("  the pair in the /m/ scan (truth): %.3f mm apart\n", r.true_closed_distance);
    fs::remove_all(root());
    fs::create_directories(root());
    r.model_file = root() / "model.glb";
    write_dense_model_glb(r.model_file, r.model);
    return r;
  }();
  return f;
}

Eigen::Vector3d vertex(const DenseModel& m, int v, const Eigen::VectorXf& alpha) {
  return (m.mean.positions.row(v).transpose() + m.position_modes.middleRows(3 * v, 3) * alpha).cast<double>();
}

double lip_distance(const Fixture& f, const Eigen::VectorXf& a) {
  return (vertex(f.model, f.upper, a) - vertex(f.model, f.lower, a)).norm();
}
double mouth_width(const Fixture& f, const Eigen::VectorXf& a) {
  return (vertex(f.model, f.corner_l, a) - vertex(f.model, f.corner_r, a)).norm();
}

PhonemeTimeline timeline(const std::vector<std::pair<std::string, double>>& phones, double start = 0.3) {
  PhonemeTimeline t;
  t.source = "test";
  for (const auto& [label, duration] : phones) {
    if (!label.empty()) t.intervals.push_back({start, start + duration, label, 0});
    start += duration;
  }
  return t;
}

CoarticulationResult blend(const PhonemeTimeline& t, const std::string& table_name = "fr") {
  const VisemeTable table = read_viseme_table(assets() / "visemes" / (table_name + ".visemes"));
  return coarticulate(t, table, class_targets(table, fixture().model.visemes, "model"),
                      fixture().model.mode_names);
}

Eigen::VectorXf viseme(const std::string& label) {
  for (const auto& [l, a] : fixture().model.visemes)
    if (l == label) return a.cast<float>();
  FAIL("no viseme " << label);
  return {};
}

// Mean of the frames whose time lies in [a, b).
Eigen::VectorXf mean_over(const Track& t, double a, double b) {
  Eigen::VectorXf sum = Eigen::VectorXf::Zero(t.mode_count());
  int n = 0;
  for (int i = 0; i < t.frame_count(); ++i)
    if (t.times[i] >= a && t.times[i] < b) sum += t.coefficients.row(i).transpose(), ++n;
  return sum / std::max(n, 1);
}

test::CommandResult densehead(const std::string& arguments) {
  return test::run_command(std::string(DENSEHEAD_BINARY) + " " + arguments);
}

}  // namespace

TEST_CASE("track (sample model): bilabials close the lips, vowels open them") {
  const Fixture& f = fixture();
  std::printf(
      "lip pair: model vertices %d (upper) and %d (lower); viseme m %.2f mm, a %.2f mm, neutral %.2f mm\n",
      f.upper, f.lower, lip_distance(f, viseme("m")), lip_distance(f, viseme("a")),
      lip_distance(f, viseme("neutral")));
  // "mama, papa, ba!" at a brisk rate, and the same bilabials between rounded and spread vowels.
  const PhonemeTimeline t = timeline({{"m", 0.07},
                                      {"a", 0.12},
                                      {"m", 0.06},
                                      {"a", 0.14},
                                      {"", 0.1},
                                      {"p", 0.05},
                                      {"a", 0.11},
                                      {"p", 0.06},
                                      {"a", 0.15},
                                      {"b", 0.05},
                                      {"a", 0.2},
                                      {"", 0.1},
                                      {"u", 0.12},
                                      {"m", 0.07},
                                      {"i", 0.12},
                                      {"b", 0.04},
                                      {"y", 0.12}});
  const Track track = blend(t).track;
  double worst = 0, open = 0;
  const double short_a =
      lip_distance(f, track.coefficients.row(frame_at_or_before(track, 0.3 + 0.07 + 0.06)).transpose());
  std::printf("the first /a/ (120 ms between two /m/) opens the lips to %.2f mm at its centre\n", short_a);
  for (int i = 0; i < track.frame_count(); ++i) {
    const std::string& p = track.phonemes[size_t(i)];
    const double d = lip_distance(f, track.coefficients.row(i).transpose());
    if (p == "m" || p == "p" || p == "b") worst = std::max(worst, d);
    if (p == "a") open = std::max(open, d);
  }
  std::printf("bilabials: largest lip distance inside /p b m/ %.3f mm; widest /a/ %.2f mm\n", worst, open);
  // Closed as far as the truth is (a model built before the dots gave 0.75 mm, closer than the scan itself).
  REQUIRE(f.true_closed_distance > 0);
  CHECK(worst < f.true_closed_distance + 0.3);
  CHECK(open > 5.0);  // the test would pass trivially if nothing opened
}

TEST_CASE("track (sample model): rounding is anticipated (/s/ before /u/ is rounder than before /i/)") {
  const Fixture& f = fixture();
  const double s0 = 0.3 + 0.15, s1 = s0 + 0.1;  // the /s/ of "a s u" / "a s i"
  const Track su = blend(timeline({{"a", 0.15}, {"s", 0.1}, {"u", 0.2}})).track;
  const Track si = blend(timeline({{"a", 0.15}, {"s", 0.1}, {"i", 0.2}})).track;
  const double w_su = mouth_width(f, mean_over(su, s0, s1)), w_si = mouth_width(f, mean_over(si, s0, s1));
  std::printf("anticipation: mouth width in /s/ before /u/ %.2f mm, before /i/ %.2f mm (u %.2f, i %.2f)\n",
              w_su, w_si, mouth_width(f, viseme("u")), mouth_width(f, viseme("i")));
  REQUIRE(mouth_width(f, viseme("u")) < mouth_width(f, viseme("i")) - 2.0);  // the visemes differ in rounding
  CHECK(w_su < w_si - 1.0);
}

TEST_CASE("track (sample model): continuous, and an isolated long vowel reaches its target within 5 %") {
  const Fixture& f = fixture();
  const VisemeTable table = read_viseme_table(assets() / "visemes/en.visemes");
  const std::vector<Eigen::VectorXd> targets = class_targets(table, f.model.visemes, "model");
  const Track t =
      blend(read_textgrid(fs::path(DENSEHEAD_SOURCE_DIR) / "tests/data/mfa-english/mfa_michael.TextGrid"),
            "en")
          .track;
  // Largest frame-to-frame motion of any vertex (mm), blended and with each frame at its phoneme's target
  // (no coarticulation: a jump at every boundary). Threshold: a quarter of the largest such jump, i.e. no
  // gesture faster than 4 frames (33 ms at 120 Hz, about the quickest lip closure or release in speech).
  auto largest_step = [&](auto alpha_of, int& at) {
    double step = 0;
    for (int i = 1; i < t.frame_count(); ++i) {
      const Eigen::VectorXf motion = f.model.position_modes * (alpha_of(i) - alpha_of(i - 1));
      const double largest = motion.reshaped(3, f.model.vertex_count()).colwise().norm().maxCoeff();
      if (largest > step) step = largest, at = i;
    }
    return step;
  };
  int at = 0, jump_at = 0;
  const double step =
      largest_step([&](int i) -> Eigen::VectorXf { return t.coefficients.row(i).transpose(); }, at);
  const double jump = largest_step(
      [&](int i) -> Eigen::VectorXf {
        const int c = table.class_of(t.phonemes[size_t(i)]);
        return targets[size_t(c < 0 ? table.silence : c)].cast<float>();
      },
      jump_at);
  std::printf(
      "continuity: largest vertex step between frames %.3f mm at %.3f s (/%s/ -> /%s/); without blending "
      "%.3f mm at %.3f s; %d frames\n",
      step, t.times[at], t.phonemes[size_t(at - 1)].c_str(), t.phonemes[size_t(at)].c_str(), jump,
      t.times[jump_at], t.frame_count());
  CHECK(step < 0.25 * jump);

  const Track v = blend(timeline({{"", 0.5}, {"a", 0.4}, {"", 0.5}}, 0.0)).track;
  const Eigen::VectorXf at_centre = v.coefficients.row(dh::frame_at_or_before(v, 0.7)).transpose();
  const Eigen::VectorXf target = viseme("a"), rest = viseme("neutral");
  const double miss = (f.model.position_modes * (at_centre - target)).norm(),
               span = (f.model.position_modes * (target - rest)).norm();
  std::printf("long vowel: distance to the /a/ target at the centre %.2f %% of /a/ - neutral\n",
              100 * miss / span);
  CHECK(miss < 0.05 * span);
}

TEST_CASE("track (sample model): a trailing silence is played out, and the face comes back to rest in it") {
  // /a/ from 0.3 s to 0.6 s, then the recording's silence to 1.6 s (a TextGrid's xmax, a last `sil` row).
  PhonemeTimeline t = timeline({{"a", 0.3}});
  t.end = 1.6;
  const Track v = blend(t).track;
  CHECK(v.times[v.frame_count() - 1] == doctest::Approx(1.6).epsilon(1e-3));
  const Eigen::VectorXf last = v.coefficients.row(v.frame_count() - 1).transpose();
  const Eigen::VectorXf target = viseme("a"), rest = viseme("neutral");
  const double miss = (fixture().model.position_modes * (last - rest)).norm(),
               span = (fixture().model.position_modes * (target - rest)).norm();
  std::printf("trailing silence: the last frame's distance to neutral %.2f %% of /a/ - neutral\n",
              100 * miss / span);
  CHECK(miss < 0.05 * span);
}

TEST_CASE("track (sample model): unknown symbols are counted and given the silence shape") {
  const CoarticulationResult r =
      blend(timeline({{"a", 0.1}, {"QQ", 0.1}, {"a", 0.1}, {"QQ", 0.1}, {"XY", 0.1}}));
  REQUIRE(r.unknown.size() == 2);
  CHECK(r.unknown[0] == std::pair<std::string, int>{"QQ", 2});
  CHECK(r.unknown[1] == std::pair<std::string, int>{"XY", 1});
}

TEST_CASE("densehead track: a real MFA TextGrid to a track render can play, bad input fails cleanly") {
  const Fixture& f = fixture();
  const fs::path dir = root() / "cli";
  fs::create_directories(dir);
  const std::string common = "track --model " + f.model_file.string() + " --out " + (dir / "t.csv").string();
  const test::CommandResult ok = densehead(common + " --visemes en --phonemes " + DENSEHEAD_SOURCE_DIR +
                                           "/tests/data/mfa-english/mfa_michael.TextGrid --rate 60");
  INFO(ok.output);
  REQUIRE(ok.exit_code == 0);
  const Track t = read_track_csv(dir / "t.csv");
  CHECK(t.mode_count() == f.model.mode_count());
  CHECK(t.rate_hz == 60.0);
  CHECK(t.times[t.frame_count() - 1] == doctest::Approx(1.35).epsilon(0.02));
  CHECK(t.phonemes[0] == "m");
  fs::remove(dir / "t.csv");

  auto fails = [&](const std::string& name, const std::string& text, const std::string& extra,
                   std::initializer_list<std::string> fragments) {
    const fs::path input = dir / name;
    std::ofstream(input, std::ios::binary | std::ios::trunc) << text;
    const test::CommandResult r = densehead(common + " --phonemes " + input.string() + " " + extra);
    INFO(name << ": " << r.output);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find(input.string()) != std::string::npos);
    for (const auto& frag : fragments) CHECK(r.output.find(frag) != std::string::npos);
    CHECK(!fs::exists(dir / "t.csv"));
  };
  fails("overlap.csv", "0,0.2,a\n0.1,0.3,m\n", "", {"line 2", "non-overlapping"});
  fails("unsorted.lab", "2000000 3000000 a\n0 1000000 m\n", "", {"line 2", "sorted"});
  fails("negative.pho", "a 100\nm -20\n", "", {"line 2", "positive duration"});
  fails("empty.csv", "", "", {"no phonemes"});
  fails("points.TextGrid",
        "File type = \"ooTextFile\"\nObject class = "
        "\"TextGrid\"\n0\n1\n<exists>\n1\n\"TextTier\"\n\"phones\"\n0\n1\n0\n",
        "", {"line 7", "point tier"});
  const fs::path table = dir / "bad.visemes";
  std::ofstream(table) << "class silence neutral 1 30 30 1 0.5\nclass round W 1 1 1 1 0\n";
  std::ofstream(dir / "unknown.csv") << "0,0.2,a\n0.2,0.3,QQ\n";
  const test::CommandResult bad_table =
      densehead(common + " --phonemes " + (dir / "unknown.csv").string() + " --visemes " + table.string());
  INFO(bad_table.output);
  CHECK(bad_table.exit_code == 1);
  CHECK(bad_table.output.find("bad.visemes: at line 2") != std::string::npos);
  CHECK(bad_table.output.find("viseme 'W'") != std::string::npos);
  CHECK(!fs::exists(dir / "t.csv"));
  const test::CommandResult unknown =
      densehead(common + " --phonemes " + (dir / "unknown.csv").string() + " --visemes en");
  INFO(unknown.output);
  CHECK(unknown.exit_code == 0);
  CHECK(unknown.output.find("warning: " + (dir / "unknown.csv").string() + ": phoneme 'QQ' (1 time)") !=
        std::string::npos);
  CHECK(unknown.output.find("phoneme 'a'") == std::string::npos);  // `a` is in the English table
}

namespace {

// Mean over frames of the dense RMS distance (all vertices, mm) between the shapes of two tracks' rows.
double dense_error(const DenseModel& m, const Track& a, const Track& b) {
  REQUIRE(a.frame_count() == b.frame_count());
  double sum = 0;
  for (int i = 0; i < a.frame_count(); ++i) {
    const Eigen::VectorXf d = m.position_modes * (a.coefficients.row(i) - b.coefficients.row(i)).transpose();
    sum += std::sqrt(d.squaredNorm() / m.vertex_count());
  }
  return sum / a.frame_count();
}

}  // namespace

TEST_CASE(
    "track from markers (sample model): the unseen capture replayed, robust to 30 % more missing lip "
    "markers") {
  const Fixture& f = fixture();
  REQUIRE(f.model.sparse);
  SynthOptions o;
  o.assets_dir = default_assets_dir(assets());
  o.capture = "facial";  // never seen by the build
  o.frames = 1200;
  o.scans = false;
  o.threads = 2;
  const SampleDataset data = synthesize_sample(o);
  // Truth: the noise-free capture, every marker seen, projected without prior.
  MarkerSequence clean = data.markers;
  clean.positions = data.markers_capture;
  clean.observed.setOnes();
  MarkerTrackOptions exact;
  exact.noise_mm = 0;
  const MarkerTrackResult truth = track_from_markers(clean, *f.model.sparse, exact);
  REQUIRE(truth.track.frame_count() == clean.frame_count());

  const MarkerTrackResult ours = track_from_markers(data.markers, *f.model.sparse);
  // 30 % of the lip markers seen in a frame removed at random, on top of the capture's own occlusions.
  MarkerSequence fewer = data.markers;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  const std::vector<int> lips = data.layout.lip_markers();
  int removed = 0;
  for (int t = 0; t < fewer.frame_count(); ++t)
    for (int m : lips)
      if (fewer.observed(t, m) && u(rng) < 0.3) fewer.observed(t, m) = 0, ++removed;
  const MarkerTrackResult sparse = track_from_markers(fewer, *f.model.sparse);
  MarkerTrackOptions plain;
  plain.noise_mm = 0;
  const MarkerTrackResult sparse_no_prior = track_from_markers(fewer, *f.model.sparse, plain);

  // Compare on the frames all four aligned (the same unless rigid markers were missing).
  auto common = [&](const MarkerTrackResult& r) {
    Track t;
    t.mode_names = r.track.mode_names;
    std::vector<int> rows;
    for (size_t i = 0; i < r.frames.size(); ++i)
      if (std::find(ours.frames.begin(), ours.frames.end(), r.frames[i]) != ours.frames.end() &&
          std::find(sparse.frames.begin(), sparse.frames.end(), r.frames[i]) != sparse.frames.end())
        rows.push_back(int(i));
    t.times.resize(Eigen::Index(rows.size()));
    t.coefficients.resize(Eigen::Index(rows.size()), r.track.mode_count());
    for (size_t k = 0; k < rows.size(); ++k)
      t.times[Eigen::Index(k)] = r.track.times[rows[k]],
      t.coefficients.row(Eigen::Index(k)) = r.track.coefficients.row(rows[k]);
    return t;
  };
  const double e_ours = dense_error(f.model, common(ours), common(truth));
  const double e_fewer = dense_error(f.model, common(sparse), common(truth));
  const double e_fewer_plain = dense_error(f.model, common(sparse_no_prior), common(truth));
  std::printf(
      "markers (facial, %d frames): dense error against the true projection %.3f mm; with %d more lip "
      "markers removed (30 %%) %.3f mm (%.2fx), without the sigma prior %.3f mm; residual mean %.3f mm, "
      "missing %.1f per frame\n",
      clean.frame_count(), e_ours, removed, e_fewer, e_fewer / e_ours, e_fewer_plain,
      ours.residual_rms.mean(), ours.missing.cast<double>().mean());
  CHECK(e_ours < 0.5);
  CHECK(e_fewer < 2 * e_ours);
  // The model's own speaker: nothing implausible. The same capture with the face markers 30 % further from
  // the head's centre (another face, or other units) and the rigid ones moved: all three warnings.
  CHECK(ours.warnings.empty());
  MarkerSequence other = data.markers;
  const Eigen::Vector3f centre =
      data.markers_capture.row(0).reshaped(3, other.marker_count()).rowwise().mean();
  for (int t = 0; t < other.frame_count(); ++t)
    for (int m = 0; m < other.marker_count(); ++m)
      other.positions.block<1, 3>(t, 3 * m) =
          (centre + 1.3f * (other.positions.block<1, 3>(t, 3 * m).transpose() - centre)).transpose();
  const MarkerTrackResult wrong = track_from_markers(other, *f.model.sparse);
  for (const std::string& w : wrong.warnings) std::printf("implausible capture: %s\n", w.c_str());
  REQUIRE(wrong.warnings.size() >= 2);
  CHECK(wrong.warnings[0].find("rigid markers lie") != std::string::npos);
  CHECK(wrong.warnings[1].find("explain the capture's markers to") != std::string::npos);

  // The same through `densehead track --markers` (a TRC file), with its report.
  const fs::path dir = root() / "markers";
  fs::create_directories(dir);
  write_trc(dir / "facial.trc", data.markers);
  const test::CommandResult run =
      densehead("track --model " + f.model_file.string() + " --markers " + (dir / "facial.trc").string() +
                " --out " + (dir / "t.csv").string() + " --report " + (dir / "r.json").string());
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const Track cli = read_track_csv(dir / "t.csv");
  REQUIRE(cli.frame_count() == ours.track.frame_count());
  CHECK((cli.coefficients - ours.track.coefficients).cwiseAbs().maxCoeff() < 1e-3f);
  CHECK(cli.mode_names == f.model.mode_names);
  const std::string report = read_file_bytes(dir / "r.json");
  CHECK(report.find("\"residual_rms_mm\"") != std::string::npos);
  CHECK(report.find("\"missing\"") != std::string::npos);
  // A capture without the model's rigid markers cannot be aligned: exit 1, nothing written.
  MarkerSequence renamed = data.markers;
  for (auto& label : renamed.labels) label = "X" + label;
  write_trc(dir / "renamed.trc", renamed);
  fs::remove(dir / "t.csv");
  const test::CommandResult bad =
      densehead("track --model " + f.model_file.string() + " --markers " + (dir / "renamed.trc").string() +
                " --out " + (dir / "t.csv").string());
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("renamed.trc: the capture has 0 of the model's") != std::string::npos);
  CHECK(!fs::exists(dir / "t.csv"));
  CHECK(ours.excluded_frames.size() < 10);
  CHECK(ours.residual_rms.maxCoeff() < 3.0);
}

TEST_CASE("densehead track --embed: the Khronos validator finds no errors and three.js plays the track") {
  const Fixture& f = fixture();
  const fs::path node_dir = dh::test::require_node_modules();
  const fs::path dir = root() / "embed";
  fs::create_directories(dir);
  const test::CommandResult run =
      densehead("track -q --model " + f.model_file.string() + " --visemes en --phonemes " +
                DENSEHEAD_SOURCE_DIR "/tests/data/mfa-english/mfa_michael.TextGrid --out " +
                (dir / "t.csv").string() + " --embed " + (dir / "animated.glb").string());
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const test::CommandResult valid = test::run_command("node '" + (node_dir / "validate_glb.mjs").string() +
                                                      "' '" + (dir / "animated.glb").string() + "'");
  INFO(valid.output);
  CHECK(valid.exit_code == 0);
  CHECK(valid.output.find(": 0 errors, 0 warnings,") != std::string::npos);
  const std::vector<double> times = {0.05, 0.4123, 0.9, 1.3};
  std::string list;
  for (double t : times) list += (list.empty() ? "" : ",") + std::to_string(t);
  const test::CommandResult three = test::run_command("node '" + (node_dir / "load_glb_three.mjs").string() +
                                                      "' '" + (dir / "animated.glb").string() + "' " +
                                                      std::to_string(f.model.mode_count()) + " " + list);
  INFO(three.output);
  REQUIRE(three.exit_code == 0);
  // The weights three.js plays at each time equal the track's (linear interpolation between its rows).
  const Track track = read_track_csv(dir / "t.csv");
  for (double t : times) {
    const std::string key =
        "weights at " + std::to_string(t).substr(0, std::to_string(t).find_last_not_of('0') + 1) + ": ";
    const auto at = three.output.find(key);
    REQUIRE_MESSAGE(at != std::string::npos, key);
    std::istringstream in(three.output.substr(at + key.size()));
    const Eigen::VectorXf expected = sample_track(track, t);
    for (int k = 0; k < f.model.mode_count(); ++k) {
      double w = 0;
      in >> w;
      CHECK(w == doctest::Approx(expected[k])
                     .epsilon(1e-4)
                     .scale(std::max(1.0, double(expected.cwiseAbs().maxCoeff()))));
    }
  }
}

TEST_CASE("densehead say: French and English through espeak-ng, the track as long as the audio") {
  const Fixture& f = fixture();
  const fs::path dir = root() / "say";
  fs::create_directories(dir);
  struct Case {
    const char* lang;
    const char* text;
  };
  for (const Case& c : {Case{"fr", "Bonjour, je suis une tête parlante."},
                        Case{"en", "Hello, I am a talking head. Thank you for listening."}}) {
    CAPTURE(c.lang);
    const fs::path out = dir / c.lang;
    for (const char* ext : {".wav", ".TextGrid", ".csv"}) fs::remove(out.string() + ext);
    const test::CommandResult run = densehead("say --model " + f.model_file.string() + " --lang " + c.lang +
                                              " --text \"" + c.text + "\" --out " + out.string());
    INFO(run.output);
    REQUIRE(run.exit_code == 0);
    CHECK(run.output.find("warning") == std::string::npos);  // every phoneme espeak-ng says is in the table
    const std::string wav = read_file_bytes(out.string() + ".wav");
    REQUIRE(wav.size() > 44);
    CHECK(wav.substr(0, 4) == "RIFF");
    CHECK(wav.substr(8, 8) == "WAVEfmt ");
    std::uint32_t rate = 0, data = 0;
    std::memcpy(&rate, wav.data() + 24, 4);
    std::memcpy(&data, wav.data() + 40, 4);
    CHECK(rate == 22050);
    CHECK(data == wav.size() - 44);
    const double seconds = data / 2.0 / rate;
    CHECK(seconds > 1.0);
    const Track track = read_track_csv(out.string() + ".csv");
    CHECK(std::abs(track.times[track.frame_count() - 1] - seconds) <= 1.0 / 120);
    const PhonemeTimeline grid = read_textgrid(out.string() + ".TextGrid");
    CHECK(grid.intervals.size() > 15);
    CHECK(grid.intervals.back().end <= seconds + 1e-9);
    // The bilabials espeak-ng places close the lips here too.
    for (int i = 0; i < track.frame_count(); ++i) {
      const std::string& p = track.phonemes[size_t(i)];
      if (p == "b" || p == "p" || p == "m")
        CHECK(lip_distance(f, track.coefficients.row(i).transpose()) < f.true_closed_distance + 0.3);
    }
    dh::test::require_command("praat_nogui", "praat");
    {  // it opens in Praat
      const fs::path script = fs::path(DENSEHEAD_SOURCE_DIR) / "tests/formats/praat/intervals.praat";
      const std::string listing = out.string() + ".praat.txt";
      CHECK(std::system(("praat_nogui --run '" + script.string() + "' '" + fs::absolute(out).string() +
                         ".TextGrid' phones '" + fs::absolute(listing).string() + "' '" +
                         fs::absolute(out).string() + ".long.TextGrid' '" + fs::absolute(out).string() +
                         ".short.TextGrid'")
                            .c_str()) == 0);
      CHECK(read_textgrid(out.string() + ".short.TextGrid").intervals.size() == grid.intervals.size());
    }
  }
  const test::CommandResult bad = densehead("say --model " + f.model_file.string() +
                                            " --lang en --voice no-such-voice"
                                            " --text hello --out " +
                                            (dir / "bad").string());
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("no voice 'no-such-voice'") != std::string::npos);
  CHECK(!fs::exists(dir / "bad.wav"));
  CHECK(!fs::exists(dir / "bad.csv"));
}
