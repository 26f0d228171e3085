#include "track_helpers.h"

#include <cstdio>

#include "common/error.h"
#include "synth/face_basis.h"
#include "track/track_csv.h"
#include "track/viseme_table.h"
#include "track/track_gltf.h"

namespace dh {

namespace fs = std::filesystem;

fs::path viseme_table_path(const std::string& name) {
  if (fs::is_regular_file(name)) return name;
  const fs::path bundled =
      default_assets_dir(DENSEHEAD_SOURCE_DIR "/assets") / "visemes" / (name + ".visemes");
  if (fs::is_regular_file(bundled)) return bundled;
  throw Error("--visemes: '" + name + "' is neither a file nor a bundled table (fr, en in " +
              bundled.parent_path().string() + ")");
}

void warn_unknown_phonemes(const CoarticulationResult& result, const std::string& source,
                           const fs::path& table) {
  for (const auto& [symbol, count] : result.unknown)
    std::fprintf(stderr,
                 "densehead: warning: %s: phoneme '%s' (%d time%s) is not in the viseme table %s; given the "
                 "silence shape\n",
                 source.c_str(), symbol.c_str(), count, count == 1 ? "" : "s", table.c_str());
}

SpokenTrack spoken_track(const DenseModel& model, const std::string& model_name, const std::string& text,
                         const SpeechOptions& speech_options, const std::string& table_name, double fps) {
  SpokenTrack out;
  out.table = viseme_table_path(table_name);
  const VisemeTable table = read_viseme_table(out.table);
  const std::vector<Eigen::VectorXd> targets = class_targets(table, model.visemes, model_name);
  out.speech = synthesize_speech(text, speech_options);
  CoarticulationOptions options;
  options.rate_hz = fps;
  options.end_time = out.speech.duration();
  out.result = coarticulate(out.speech.timeline, table, targets, model.mode_names, options);
  warn_unknown_phonemes(out.result, "espeak-ng voice " + speech_options.voice, out.table);
  return out;
}

fs::path StagedOutputs::stage(const fs::path& path) {
  files_.push_back(std::make_unique<AtomicFile>(path));
  return files_.back()->temp_path();
}

void StagedOutputs::commit() {
  for (auto& file : files_) file->commit();
}

void write_track_outputs(StagedOutputs& outputs, const std::string& csv, const std::string& embed,
                         const DenseModel& model, const Track& track, bool quiet) {
  write_track_csv(outputs.stage(csv), track);
  if (!embed.empty()) write_model_with_track(outputs.stage(embed), model, track, fs::path(csv).stem().string());
  outputs.commit();
  if (!quiet && !embed.empty())
    std::printf("wrote %s: the model with the track as glTF animation 0 (weights, LINEAR)\n", embed.c_str());
}

}  // namespace dh
