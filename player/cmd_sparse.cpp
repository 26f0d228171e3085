// densehead sparse: the sparse speech modes of a marker capture (paper §3): head-motion compensation, PCA
// with missing data, canonical modes; writes sparse.json (schema: offline/formats/sparse_model_json.h).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "command.h"
#include "common/error.h"
#include "common/timing.h"
#include "formats/marker_io.h"
#include "sparse/sparse_model_file.h"
#include "sparse/sparse_modes.h"
#include "track/track_csv.h"

namespace {

// The per-frame canonical coefficients α_t as a track: one row per used frame, time in seconds.
void write_coefficient_track(const std::string& path, const dh::SparseModesResult& result, double rate_hz) {
  const Eigen::MatrixXd& alpha = result.pca.coefficients;  // used frames × q
  dh::Track track;
  track.mode_names = dh::default_mode_names(static_cast<int>(alpha.cols()));
  track.coefficients = alpha.cast<float>();
  track.times.resize(alpha.rows());
  for (Eigen::Index row = 0; row < alpha.rows(); ++row)
    track.times[row] = result.pca_frames[size_t(row)] / rate_hz;
  track.rate_hz = dh::uniform_rate(track.times);
  dh::write_track_csv(path, track);
}

struct Args {
  std::string markers, out, coefficients, rigid = "^HEAD", pose_smoothing = "auto";
  int modes = 7, max_iterations = 200, threads = 0, pose_passes = 0;
  double variance = 0, tolerance = 1e-6;
  bool quiet = false;
};

// --pose-smoothing: 'auto' or a number of frames.
void set_pose_smoothing(const std::string& text, dh::HeadAlignmentOptions& head) {
  if (text == "auto") {
    head.pose_smoothing = -1;
    return;
  }
  size_t used = 0;
  int frames = -1;
  try {
    frames = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || frames < 0 || frames > 100000)
    throw dh::Error("--pose-smoothing: expected 'auto' or a number of frames >= 0, got '" + text + "'");
  head.pose_smoothing = frames;
  head.pose_smoothing_max = std::max(frames, 1);
}

dh::SparseModesOptions sparse_options(const Args& args,
                                      const std::function<void(const std::string&)>& progress) {
  dh::SparseModesOptions options;
  options.rigid_pattern = args.rigid;
  options.compensate_head_motion = args.rigid != "none";
  options.modes = args.modes;
  options.variance = args.variance;
  options.tolerance = args.tolerance;
  options.max_iterations = args.max_iterations;
  options.threads = args.threads;
  options.progress = progress;
  set_pose_smoothing(args.pose_smoothing, options.head);
  options.model_pose_passes = args.pose_passes;
  return options;
}

// What was written and how it was obtained: frames, head alignment, R, EM, the modes' variances.
void print_summary(const Args& args, const dh::SparseModesResult& result, double seconds) {
  const dh::SparseModel& model = result.model;
  const dh::PcaMissingResult& pca = result.pca;
  std::printf("wrote %s: %d markers, %d modes (%.2f s)\n", args.out.c_str(), model.marker_count(),
              model.mode_count(), seconds);
  std::printf("  frames: %d in, %zu aligned, %zu used, %zu excluded", result.input_frames,
              result.head.aligned_frames.size(), result.pca_frames.size(), result.excluded_frames.size());
  if (!result.excluded_frames.empty())
    std::printf(
        " (%zu with fewer than 3 rigid markers visible, %d with nothing observed, %d with only rigid "
        "markers)",
        result.head.excluded_frames.size(), result.frames_without_markers, result.frames_only_rigid);
  const bool compensated = args.rigid != "none";
  if (!compensated)
    std::printf("\n  head: motion not compensated (--rigid-markers none: the capture is taken as stabilised)\n");
  else
    std::printf("\n  head: %zu rigid markers matching '%s'; rigid-fit residual median %.3f mm, max %.3f mm\n",
                result.head.rigid_markers.size(), args.rigid.c_str(), result.head.residual_median_mm,
                result.head.residual_max_mm);
  if (compensated && result.head.pose_smoothing > 0)
    std::printf(
        "        poses smoothed over ±%d frames%s: rotation changed by median %.4f deg, max %.4f deg\n",
        result.head.pose_smoothing, args.pose_smoothing == "auto" ? " (auto)" : "",
        result.head.smoothing_change_median_deg, result.head.smoothing_change_max_deg);
  else if (compensated)
    std::printf("        poses not smoothed (--pose-smoothing 0)\n");
  if (!result.dropped_markers.empty()) {
    std::printf("  dropped (never observed):");
    for (const auto& label : result.dropped_markers) std::printf(" %s", label.c_str());
    std::printf("\n");
  }
  std::printf("  R: %zu of %d markers seen in every used frame; %d observation patterns; initialisation %s\n",
              pca.always_observed.size(), model.marker_count(), pca.patterns,
              dh::to_string(pca.initialisation));
  if (!pca.initialisation_note.empty()) std::printf("    (%s)\n", pca.initialisation_note.c_str());
  std::printf("  EM: %d iterations, stopped on %s: %s\n", pca.iterations, dh::to_string(pca.stop_reason),
              pca.stop_message.c_str());
  if (!pca.log.empty())
    std::printf("      observed-entry RMS %.4f mm (first iteration %.4f mm)\n", pca.log.back().rms_mm,
                pca.log.front().rms_mm);
  std::printf("  mode   sigma (mm)   explained   cumulative\n");
  double cumulative = 0;
  for (int k = 0; k < model.mode_count(); ++k) {
    cumulative += model.explained_variance(k);
    std::printf("  %4d   %10.3f   %8.2f %%   %8.2f %%\n", k + 1, model.sigma(k),
                100 * model.explained_variance(k), 100 * cumulative);
  }
  if (args.variance > 0 && cumulative < args.variance)
    std::printf("  note: --variance %.3g was chosen on the step-1 PCA; the final modes explain %.2f %%\n",
                args.variance, 100 * cumulative);
}

std::function<int()> setup(CLI::App& app) {
  auto args = std::make_shared<Args>();
  app.description(
      "Sparse speech modes of a marker capture (paper §3): every frame is aligned to a reference head pose\n"
      "with its visible rigid markers (least-squares rigid fit), then PCA with missing data: classical PCA\n"
      "on the markers seen in every frame, least squares for the others, EM refinement until the relative\n"
      "decrease of the observed-entry error is below --tolerance (or --max-iterations), and a canonical\n"
      "basis (orthonormal modes sorted by variance, fixed signs). Writes sparse.json.");
  app.add_option("--markers", args->markers, "Marker sequence (.c3d, .trc or .csv)")->required();
  app.add_option("--out", args->out, "Output sparse.json (written atomically)")->required();
  app.add_option("--coefficients", args->coefficients,
                 "Also write the coefficient track: CSV `time,mode1,…,modeq`, one row per used frame "
                 "(what `densehead render --track` plays)");
  // Speech needs 5-7 (paper §3); the EM's time and memory grow with q² (500 modes: > 10 min, 11 GB).
  auto* modes = app.add_option("--modes", args->modes, "Number of modes q (1-64)")
                    ->check(CLI::Range(1, 64))
                    ->capture_default_str();
  app.add_option("--variance", args->variance,
                 "Instead of --modes: the smallest q whose modes explain this fraction of the variance")
      ->check(dh::kFraction)
      ->excludes(modes);
  app.add_option("--rigid-markers", args->rigid,
                 "Regular expression (ECMAScript) for the rigid head markers; none = the capture is already\n"
                 "stabilised (in the head frame): no head-motion compensation, every marker a face marker")
      ->capture_default_str();
  app.add_option("--pose-smoothing", args->pose_smoothing,
                 "Temporal smoothing of the head poses: FRAMES = local quartic fit over ±FRAMES frames, 0 = off\n"
                 "(per-frame rigid fits as they are), auto = the window (4-64 frames) with the smallest\n"
                 "leave-one-out error of the rotation fit. Per-frame fits of a few noisy head markers jitter;\n"
                 "unsmoothed, the jitter is learned as extra modes")
      ->capture_default_str();
  app.add_option("--pose-from-all-markers", args->pose_passes,
                 "After the first modes, fit each frame's head pose again to every marker, the modes as the\n"
                 "face's deformation, then the PCA again; this many passes (0 = the rigid markers' fits only).\n"
                 "For a capture with few rigid markers: 5 on the forehead, 3 passes: 2.79x -> 1.44x the oracle")
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
  app.add_option("--tolerance", args->tolerance, "EM stops when the relative decrease is below this")
      ->check(dh::kNonNegative)
      ->capture_default_str();
  app.add_option("--max-iterations", args->max_iterations, "EM iteration cap")
      ->check(dh::kPositive)
      ->capture_default_str();
  app.add_option("--threads", args->threads, "Threads (0 = all cores; the result does not depend on it)")
      ->check(dh::kNonNegative);
  app.add_flag("-q,--quiet", args->quiet, "No progress on stderr");
  return [args]() {
    const auto start = std::chrono::steady_clock::now();
    auto progress = [args](const std::string& line) {
      if (!args->quiet) std::fprintf(stderr, "sparse: %s\n", line.c_str());
    };
    progress("reading " + args->markers);
    const dh::MarkerSequence markers = dh::read_markers(args->markers);
    const dh::SparseModesOptions options = sparse_options(*args, progress);
    const dh::SparseModesResult result =
        dh::naming_flags({{"rigid_pattern", "--rigid-markers"},
                          {"modes", "--modes"},
                          {"variance", "--variance"},
                          {"tolerance", "--tolerance"},
                          {"max_iterations", "--max-iterations"}},
                         [&] { return dh::compute_sparse_modes(markers, options); });
    dh::write_sparse_model_json(args->out, dh::make_sparse_model_file(result, options));
    if (!args->coefficients.empty()) write_coefficient_track(args->coefficients, result, markers.rate_hz);
    print_summary(*args, result, dh::seconds_since(start));
    for (const auto& w : result.warnings) std::fprintf(stderr, "sparse: warning: %s\n", w.c_str());
    return 0;
  };
}

const dh::CommandRegistration registration{
    {"sparse", "Sparse speech modes: head alignment + PCA with missing data -> sparse.json", 20, setup}};

}  // namespace
