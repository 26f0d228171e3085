// densehead track: a coefficient track for a dense model from a phoneme timeline (TextGrid, HTK .lab,
// MBROLA .pho, CSV) through the viseme table and Cohen–Massaro dominance blending, or from a new marker
// capture of the model's speaker (least squares with the model's σ as prior).
//
//   densehead track --model model.glb --phonemes FILE --out t.csv [--tier phones] [--rate 120] [--visemes
//   fr|en|FILE] densehead track --model model.glb --markers SEQ --out t.csv [--report r.json] [--noise 0.2]
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "command.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/dense_model_io.h"
#include "formats/marker_io.h"
#include "formats/phoneme_io.h"
#include "track/coarticulation.h"
#include "track/marker_track.h"
#include "track/viseme_table.h"
#include "track_helpers.h"

namespace {

namespace fs = std::filesystem;

struct Args {
  std::string model, phonemes, markers, out, report, embed, tier = "phones", visemes = "fr";
  double rate = 120, noise = 0.2;
  bool quiet = false;
};

int track_from_phonemes(const Args& args, const dh::DenseModel& model) {
  const fs::path table_path = dh::viseme_table_path(args.visemes);
  const dh::VisemeTable table = dh::read_viseme_table(table_path);
  const std::vector<Eigen::VectorXd> targets = dh::class_targets(table, model.visemes, args.model);
  const dh::PhonemeTimeline timeline = dh::read_phoneme_timeline(args.phonemes, args.tier);
  dh::CoarticulationOptions options;
  options.rate_hz = args.rate;
  const dh::CoarticulationResult result =
      dh::coarticulate(timeline, table, targets, model.mode_names, options);
  dh::warn_unknown_phonemes(result, args.phonemes, table_path);
  dh::StagedOutputs outputs;
  dh::write_track_outputs(outputs, args.out, args.embed, model, result.track, args.quiet);
  const dh::Track& t = result.track;
  if (!args.quiet)
    std::printf("wrote %s: %d frames at %g frames/s (%.3f s), %zu phonemes%s%s, viseme table %s\n",
                args.out.c_str(), t.frame_count(), args.rate, t.times[t.frame_count() - 1] - t.times[0],
                timeline.intervals.size(), timeline.tier.empty() ? "" : " from tier ", timeline.tier.c_str(),
                table_path.filename().c_str());
  return 0;
}

int track_from_marker_file(const Args& args, const dh::DenseModel& model) {
  if (!model.sparse)
    throw dh::file_error(args.model, "",
                         "the model carries no sparse model (extras.sparse); --markers needs one");
  const dh::MarkerSequence markers = dh::read_markers(args.markers);
  dh::MarkerTrackOptions options;
  options.noise_mm = args.noise;
  dh::MarkerTrackResult r;
  try {
    r = dh::track_from_markers(markers, *model.sparse, options);
  } catch (const dh::Error& e) {
    throw dh::Error(args.markers + ": " + e.what());
  }
  r.track.mode_names = model.mode_names;
  for (const std::string& w : r.warnings)
    std::fprintf(stderr, "densehead: warning: %s: %s\n", args.markers.c_str(), w.c_str());
  dh::StagedOutputs outputs;  // the report, the track and the embedded model are renamed into place together
  if (!args.report.empty()) {
    nlohmann::json frames = nlohmann::json::array();
    for (int i = 0; i < r.track.frame_count(); ++i)
      frames.push_back({{"frame", r.frames[size_t(i)]},
                        {"time", r.track.times[i]},
                        {"residual_rms_mm", r.residual_rms[i]},
                        {"missing", r.missing[i]}});
    const nlohmann::json report = {{"markers", args.markers},
                                   {"model", args.model},
                                   {"noise_mm", args.noise},
                                   {"frames_in", markers.frame_count()},
                                   {"excluded_frames", r.excluded_frames},
                                   {"absent_markers", r.absent_labels},
                                   {"rigid_reference_rms_mm", r.rigid_fit_rms_mm},
                                   {"warnings", r.warnings},
                                   {"frames", frames}};
    dh::write_file_atomic(outputs.stage(args.report), report.dump(1) + "\n");
  }
  dh::write_track_outputs(outputs, args.out, args.embed, model, r.track, args.quiet);
  if (!args.quiet) {
    const double median = r.residual_rms.size() ? [&] {
      std::vector<double> v(r.residual_rms.data(), r.residual_rms.data() + r.residual_rms.size());
      std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
      return v[v.size() / 2];
    }() : 0.0;
    std::printf(
        "wrote %s: %d frames (%zu excluded: fewer than 3 rigid markers), residual median %.3f mm, "
        "missing markers per frame %.1f on average; rigid reference fit %.3f mm\n",
        args.out.c_str(), r.track.frame_count(), r.excluded_frames.size(), median,
        r.missing.size() ? r.missing.cast<double>().mean() : 0.0, r.rigid_fit_rms_mm);
  }
  return 0;
}

std::function<int()> setup(CLI::App& app) {
  auto args = std::make_shared<Args>();
  app.description(
      "Coefficient track for a dense model from a phoneme timeline: each phoneme's viseme (viseme table:\n"
      "assets/visemes/fr.visemes by default, en.visemes for ARPAbet and MFA English) gives a target, the\n"
      "model's alpha for that viseme; targets are blended over time by Cohen-Massaro dominance functions\n"
      "(coarticulation). Timelines: Praat TextGrid (interval tier --tier, or '<speaker> - TIER'), HTK .lab,\n"
      "MBROLA .pho, CSV start,end,phoneme. Or, with --markers, a new capture of the model's speaker: per "
      "frame\n"
      "least squares on the observed markers, the model's sigma as prior. Writes CSV "
      "`time,<modes>[,phoneme]`\n"
      "(what render --track plays); --embed also writes the model with the track as its glTF animation.");
  app.add_option("--model", args->model, "Dense model (model.glb from `densehead build`)")->required();
  auto* phonemes =
      app.add_option("--phonemes", args->phonemes, "Phoneme timeline (.TextGrid, .lab, .pho, .csv)");
  app.add_option("--markers", args->markers,
                 "Instead: a marker capture of the model's speaker (.c3d, .trc, .csv)")
      ->excludes(phonemes);
  app.add_option("--embed", args->embed, "Also write the model with the track as a glTF animation (OUT.glb)")
      ->check(dh::file_extension(".glb"));
  app.add_option("--report", args->report, "With --markers: per-frame residual and missing count (JSON)");
  app.add_option("--noise", args->noise,
                 "With --markers: marker noise (mm) weighing the sigma prior; 0 = none")
      ->check(dh::kNonNegative)
      ->capture_default_str();
  app.add_option("--out", args->out, "Output track CSV (written atomically)")->required();
  // A timeline's options: a marker track has the capture's frames and the model's modes.
  const std::vector<CLI::Option*> timeline_only = {
      app.add_option("--tier", args->tier, "TextGrid interval tier")->capture_default_str(),
      app.add_option("--rate", args->rate, "Frames per second")
          ->check(CLI::Range(1.0, 10000.0))
          ->capture_default_str(),
      app.add_option("--visemes", args->visemes, "Viseme table: fr, en (bundled) or a file")
          ->capture_default_str()};
  for (CLI::Option* o : timeline_only) o->excludes("--markers");
  app.add_flag("-q,--quiet", args->quiet, "No summary on stdout");
  return [args]() {
    if (args->phonemes.empty() == args->markers.empty())
      throw dh::Error("track: give --phonemes FILE or --markers SEQ");
    if (!args->report.empty() && args->markers.empty())
      throw dh::Error("track: --report goes with --markers");
    const dh::DenseModel model = dh::read_dense_model_glb(args->model);
    if (model.mode_count() == 0)
      throw dh::file_error(args->model, "",
                           "the model has no dense modes; expected a model written by `densehead build`");
    return args->markers.empty() ? track_from_phonemes(*args, model) : track_from_marker_file(*args, model);
  };
}

}  // namespace

namespace {
const dh::CommandRegistration registration{
    {"track", "Coefficient track from a phoneme timeline (TextGrid, .lab, .pho, CSV) or markers -> track.csv",
     50, setup}};
}  // namespace
