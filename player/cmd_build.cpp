// densehead build: the whole offline stage (paper §3 + §4): sparse modes from the marker capture (or read
// back from the sparse.json of `densehead sparse`), the sparse model fitted to every viseme scan, physically
// matched visemes by the affine normal transfer, dense modes by least squares, written as model.glb (glTF 2.0
// binary) with optional reports.
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "command.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/format.h"
#include "common/timing.h"
#include "dense/build_model.h"
#include "dense/build_report.h"
#include "formats/dense_model_io.h"
#include "formats/marker_io.h"
#include "formats/scan_folder.h"
#include "sparse/sparse_model_file.h"
#include "synth/build_truth.h"
#include "synth/sample_truth.h"

namespace {

struct Args {
  std::string markers, sparse, scans, out, reference = "a", triangulation, rigid = "^HEAD", truth;
  std::vector<std::string> reports;
  int modes = 7, threads = 0, pose_passes = 0;
  bool scale = false, quiet = false, no_loo = false, no_head_parts = false, no_marker_dots = false,
       keep_marker_paint = false, no_second_pass = false, no_normal_slide = false, no_texture_slide = false,
       keep_uncorrelated = false, no_unfold = false;
};

// Refuses what would fail at the end before doing the work: report names, output folders where no file can
// be created (read-only, no permission).
void check_outputs(const Args& args) {
  std::vector<std::string> outputs{args.out};
  for (const auto& r : args.reports) {
    const std::string ext = std::filesystem::path(r).extension().string();
    if (ext != ".json" && ext != ".html")
      throw dh::Error("--report " + r + ": expected a .json or .html file name");
    outputs.push_back(r);
  }
  for (const auto& o : outputs) {
    const std::filesystem::path parent = std::filesystem::absolute(o).parent_path();
    std::error_code ec;
    if (!std::filesystem::is_directory(parent, ec))
      throw dh::file_error(o, "", "cannot be written: the folder " + parent.string() + " does not exist");
    const std::filesystem::path probe = parent / (".densehead-probe-" + std::to_string(::getpid()));
    std::FILE* f = std::fopen(probe.c_str(), "wb");
    if (!f)
      throw dh::file_error(o, "",
                           "cannot be written: no file can be created in the folder " + parent.string() +
                               " (" + std::strerror(errno) + ")");
    std::fclose(f);
    std::filesystem::remove(probe, ec);
  }
}

// --reference names one of the scans (checked before the sparse stage, so the message names the flag).
void check_reference(const std::string& reference, const std::vector<dh::LabelledScan>& scans) {
  std::string have;
  for (const auto& s : scans) {
    if (s.label == reference) return;
    have += (have.empty() ? "" : ", ") + s.label;
  }
  throw dh::Error("--reference: no scan is labelled '" + reference + "' (scans: " + have + ")");
}

// The build's inputs: the capture (--markers), or the sparse stage already run on it (--sparse), and the
// scans.
struct Inputs {
  dh::MarkerSequence markers;                           // empty with --sparse
  std::shared_ptr<const dh::SparseModesResult> sparse;  // with --sparse
  std::vector<dh::LabelledScan> scans;
  std::optional<dh::SampleTruth> truth;  // with --truth
  double read_s = 0;
};

// --truth names the dataset's folder (`densehead synth --out DIR`) or the truth/ inside it.
std::filesystem::path dataset_folder(const std::string& truth) {
  const std::filesystem::path p(truth);
  if (!std::filesystem::exists(p / "truth" / "truth.json") && std::filesystem::exists(p / "truth.json"))
    return std::filesystem::absolute(p).parent_path();
  return p;
}

Inputs read_inputs(const Args& args, const std::function<void(const std::string&)>& progress) {
  Inputs in;
  const auto t0 = std::chrono::steady_clock::now();
  std::string what;
  if (!args.sparse.empty()) {
    progress("reading " + args.sparse);
    in.sparse = std::make_shared<const dh::SparseModesResult>(
        dh::sparse_modes_from_file(dh::read_sparse_model_json(args.sparse)));
    what = dh::format("a sparse model of %d markers and %d modes", in.sparse->model.marker_count(),
                      in.sparse->model.mode_count());
  } else {
    progress("reading " + args.markers);
    in.markers = dh::read_markers(args.markers);
    what = dh::format("%d frames x %d markers", in.markers.frame_count(), in.markers.marker_count());
  }
  progress("reading scans in " + args.scans);
  in.scans = dh::read_scan_folder(args.scans);
  if (!args.truth.empty()) {
    progress("reading the truth in " + args.truth);
    in.truth = dh::load_sample_truth(dataset_folder(args.truth));
    dh::check_scans_match_truth(in.scans, *in.truth);
  }
  in.read_s = dh::seconds_since(t0);
  progress(dh::format("read %s and %zu scans (%.3f s)", what.c_str(), in.scans.size(), in.read_s));
  return in;
}

dh::BuildOptions build_options(const Args& args, const Inputs& in,
                               const std::function<void(const std::string&)>& progress) {
  dh::BuildOptions options;
  // The front views' pictures only go into an HTML report; the openings are measured in any case.
  for (const auto& r : args.reports)
    options.mouth_opening_images |= std::filesystem::path(r).extension() == ".html";
  options.sparse.modes = args.modes;
  options.sparse.rigid_pattern = args.rigid;
  options.sparse.compensate_head_motion = args.rigid != "none";
  options.sparse.model_pose_passes = args.pose_passes;
  if (in.sparse) {  // the sparse stage is not run again: its result, with its own q
    options.sparse.reuse = in.sparse;
    options.sparse.modes = in.sparse->model.mode_count();
  }
  options.reference = args.reference;
  options.triangulation_file = args.triangulation;
  options.fit.estimate_scale = args.scale;
  options.leave_one_out = !args.no_loo;
  options.marker_dots = !args.no_marker_dots;
  options.remove_marker_paint = !args.keep_marker_paint;
  options.second_pass = !args.no_second_pass;
  if (args.no_normal_slide)
    options.transfer.slide.angle_deg = options.first_model_entries.skin_slide.angle_deg = 0;
  options.texture_slide.enabled = !args.no_texture_slide;
  options.texture_slide.drop_uncorrelated = !args.keep_uncorrelated;
  if (args.no_unfold) options.densify.unfold.rounds = 0;
  options.head_parts = !args.no_head_parts;
  options.threads = args.threads;
  options.progress = progress;
  return options;
}

// The model against the dataset's truth at the same physical points (--truth; truth_comparison.h).
dh::TruthReport compare_with_truth(const Args& args, const Inputs& in, const dh::BuildResult& result,
                                   const std::function<void(const std::string&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const dh::BuildTruth truth = dh::build_truth(result, in.scans, *in.truth);
  Eigen::MatrixXd alpha(static_cast<Eigen::Index>(result.visemes.size()), result.sparse.model.mode_count());
  for (size_t i = 0; i < result.visemes.size(); ++i) alpha.row(static_cast<Eigen::Index>(i)) = result.visemes[i].fit.alpha.transpose();
  dh::TruthReport report;
  report.source = args.truth;
  report.correspondence =
      dh::compare_with_truth(result.dense, alpha, truth.visemes, result.model.mean.triangles, result.held_out);
  report.off_the_scans = truth.off_the_scans;
  report.frame_fit_rms_mm = truth.frame_fit_rms_mm;
  progress(dh::format("measured against the truth: moving region %.3f mm RMS, %.2fx the perfect-transfer floor "
                      "(%.3f s)", report.correspondence.moving.rms_mm, report.correspondence.transfer_floor_ratio(),
                      dh::seconds_since(t0)));
  return report;
}

// Every output goes to a temporary beside its final name and is renamed only once all are complete, so a
// failure anywhere (the model, a report) leaves none of them behind.
void write_outputs(const Args& args, dh::BuildResult& result, const dh::TruthReport* truth,
                   std::chrono::steady_clock::time_point start) {
  std::vector<std::unique_ptr<dh::AtomicFile>> files;
  const auto t0 = std::chrono::steady_clock::now();
  files.push_back(std::make_unique<dh::AtomicFile>(args.out));
  dh::write_dense_model_glb(files.back()->temp_path(), result.model);
  result.timings.push_back({"write model", dh::seconds_since(t0)});
  result.timings.push_back({"end to end", dh::seconds_since(start)});
  for (const auto& r : args.reports) {
    files.push_back(std::make_unique<dh::AtomicFile>(r));
    if (std::filesystem::path(r).extension() == ".json")
      dh::write_file_atomic(files.back()->temp_path(), dh::build_report_json(result, truth).dump(1) + "\n");
    else
      dh::write_file_atomic(files.back()->temp_path(), dh::build_report_html(result, truth));
  }
  for (auto& f : files) f->commit();
}

// The build as the command runs it: inputs read and checked, the build, the truth comparison, the outputs.
int run(const Args& args) {
  const auto start = std::chrono::steady_clock::now();
  auto progress = [&args](const std::string& line) {
    if (!args.quiet) std::fprintf(stderr, "build: %s\n", line.c_str());
  };
  if (args.markers.empty() == args.sparse.empty())
    throw dh::Error("--markers (a capture) or --sparse (its sparse.json) is needed, one of them");
  check_outputs(args);
  const Inputs in = read_inputs(args, progress);
  check_reference(args.reference, in.scans);
  const dh::BuildOptions options = build_options(args, in, progress);
  dh::BuildResult result =
      dh::naming_flags({{"rigid_pattern", "--rigid-markers"}, {"modes", "--modes"}, {"reference", "--reference"}},
                       [&] { return dh::build_dense_model(in.markers, in.scans, options); });
  result.timings.insert(result.timings.begin(), {"read inputs", in.read_s});
  const std::optional<dh::TruthReport> truth =
      in.truth ? std::optional<dh::TruthReport>(compare_with_truth(args, in, result, progress)) : std::nullopt;
  write_outputs(args, result, truth ? &*truth : nullptr, start);
  progress("wrote " + args.out + (args.reports.empty() ? "" : " and the report(s)"));
  std::string parts;
  for (const dh::ModelPart& part : result.model.parts) parts += (parts.empty() ? "" : ", ") + part.name;
  std::printf("wrote %s: %d vertices, %d triangles, %d morph targets%s (%.2f s)\n", args.out.c_str(),
              result.model.vertex_count(), result.model.mean.triangle_count(), result.model.mode_count(),
              parts.empty() ? "" : (" + head parts: " + parts).c_str(), dh::seconds_since(start));
  std::fputs(dh::build_summary(result, truth ? &*truth : nullptr).c_str(), stdout);
  for (const auto& w : result.warnings) std::fprintf(stderr, "build: warning: %s\n", w.c_str());
  return 0;
}

// The subcommand's options, one statement each in the order --help lists them.
std::function<int()> setup(CLI::App& app) {
  auto args = std::make_shared<Args>();
  app.description(
      "The whole offline stage: sparse speech modes of the marker capture (paper §3), the sparse model fitted\n"
      "to every viseme scan by ICP from any pose (§4.2), physically matched visemes by the affine normal\n"
      "transfer onto the --reference scan (§4.2, Fig. 3), dense mean and modes by least squares (§4.1, eq. 3).\n"
      "Writes MODEL.glb (glTF 2.0: the dense mean, one morph target per mode, the viseme table and the sparse\n"
      "model in extras). Nothing is written when any stage fails.");
  auto* markers = app.add_option("--markers", args->markers, "Marker sequence (.c3d, .trc or .csv)");
  auto* sparse =
      app.add_option("--sparse", args->sparse,
                     "Instead of --markers: the sparse model `densehead sparse` computed (sparse.json); "
                     "the sparse stage is not run again")
          ->excludes(markers);
  app.add_option("--scans", args->scans, "Folder of viseme scans (<label>.ply/.obj/.glb; label = file stem)")
      ->required();
  app.add_option("--out", args->out, "Output model (.glb, written atomically)")
      ->required()
      ->check(dh::file_extension(".glb"));
  app.add_option("--modes", args->modes, "Number of modes q")
      ->check(dh::kPositive)
      ->capture_default_str()
      ->excludes(sparse);
  app.add_option("--reference", args->reference, "Label of the reference scan (its mesh becomes the model's)")
      ->capture_default_str();
  app.add_option("--report", args->reports, "Report file(s): .json (all diagnostics) and/or .html (plots)");
  app.add_option("--triangulation", args->triangulation,
                 "Sparse triangulation file (3 marker labels or 0-based indices per line) instead of Delaunay");
  app.add_flag("--scale", args->scale, "Also fit the scans' scale (scanner units other than mm): one common scale, the median of per-scan fits");
  app.add_option("--pose-from-all-markers", args->pose_passes,
                 "Head poses fitted again to every marker, the modes as the deformation, this many passes\n"
                 "(as in `sparse`; 0 = the rigid markers' fits only)")
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
  app.add_option("--rigid-markers", args->rigid,
                 "Regular expression for the rigid head markers; none = a stabilised capture (no head-motion\n"
                 "compensation)")
      ->capture_default_str()
      ->excludes(sparse);
  app.add_option("--threads", args->threads,
                 "Worker threads (0 = all cores; the result does not depend on it)")
      ->check(dh::kNonNegative)
      ->capture_default_str();
  app.add_flag("--no-marker-dots", args->no_marker_dots,
               "Ignore the painted markers' white dots in the scans' textures: each scan's coefficients from\n"
               "its surface fit alone (the dots are used where at least half the markers find theirs)");
  app.add_flag("--keep-marker-paint", args->keep_marker_paint,
               "Keep the painted dots in the model's texture (by default they are filled with the skin around them)");
  app.add_flag("--no-second-pass", args->no_second_pass,
               "No second pass: the inner lip (within a quarter of the mouth's width of its rim) stays filled\n"
               "between the rim and the skin beyond it, and the skin past the markers stays carried by the\n"
               "extension, instead of each looking for its skin in every scan from the first model");
  app.add_flag(
      "--no-normal-slide", args->no_normal_slide,
      "Keep each matched point where its line crosses the scan: no slide along the scan towards where it\n"
      "faces the way the markers (or, past them, the first model) say it should");
  app.add_flag("--no-texture-slide", args->no_texture_slide,
               "Do not slide the matched points to where each scan's texture (the skin's grain, the lips'\n"
               "border, the painted dots) matches the reference scan's around the same vertex");
  app.add_flag(
      "--keep-uncorrelated", args->keep_uncorrelated,
      "Keep the matched points whose texture matches the reference's nowhere around them (by default\n"
      "they are left out, except on the inner lip): for scans lit or exposed so differently that few\n"
      "patches correlate");
  app.add_flag(
      "--no-unfold", args->no_unfold,
      "Keep each vertex's mean and modes as eq. 3 solves them: by default they are smoothed towards\n"
      "their neighbours' where a viseme's coefficients turn the skin's triangles over, or the mean's\n"
      "triangles show their backs (dark specks, crumples at the lip corners)");
  app.add_flag("--no-leave-one-out", args->no_loo, "Skip the leave-one-viseme-out errors");
  app.add_flag("--no-head-parts", args->no_head_parts,
               "The scanned face alone: no mouth cavity, teeth, eyeballs or hole patches (extra meshes of MODEL.glb)");
  app.add_option("--truth", args->truth,
                 "A sample dataset's folder (`densehead synth`; or its truth/): the model measured against its\n"
                 "truth at the same physical points (report.json `truth`, report.html, the summary)");
  app.add_flag("-q,--quiet", args->quiet, "No progress on stderr");
  return [args]() { return run(*args); };
}

const dh::CommandRegistration registration{
    {"build", "Dense model from markers + scans (sparse modes, ICP, transfer, densify) -> model.glb", 30, setup}};

}  // namespace
