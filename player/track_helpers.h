// What `densehead track` and `densehead say` share: finding a viseme table, reporting unknown symbols,
// writing the track (CSV, and with --embed the model with the track as its glTF animation).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common/atomic_file.h"

#include "common/dense_model.h"
#include "speech/espeak_speech.h"
#include "track/coarticulation.h"
#include "track/track.h"

namespace dh {

// A file, else a bundled table's name (assets/visemes/NAME.visemes). Throws dh::Error naming --visemes.
std::filesystem::path viseme_table_path(const std::string& name);

// One warning line per unknown symbol, naming the timeline's source and the table.
void warn_unknown_phonemes(const CoarticulationResult& result, const std::string& source,
                           const std::filesystem::path& table);

// Text to speech and the model's track for it (what `say` writes and the player's sentence field plays):
// espeak-ng's audio and timeline, blended through the viseme table `table_name` (viseme_table_path) at
// `fps`, running to the end of the audio. Unknown phonemes are warned about on stderr.
struct SpokenTrack {
  Speech speech;
  CoarticulationResult result;
  std::filesystem::path table;
};
SpokenTrack spoken_track(const DenseModel& model, const std::string& model_name, const std::string& text,
                         const SpeechOptions& speech_options, const std::string& table_name, double fps);

// Files a command writes as one set (as `build` does): each is written to a temporary beside its final name
// and all are renamed only by commit(), so a failure or a signal before then leaves every earlier file as it
// was. stage(path) is where to write `path` (a writer's own atomic write goes there).
class StagedOutputs {
 public:
  std::filesystem::path stage(const std::filesystem::path& path);
  void commit();

 private:
  std::vector<std::unique_ptr<AtomicFile>> files_;
};

// Stages the track CSV, and when `embed` is not empty the model with the track as glTF animation 0, then
// commits `outputs` (with whatever the command staged before).
void write_track_outputs(StagedOutputs& outputs, const std::string& csv, const std::string& embed,
                         const DenseModel& model, const Track& track, bool quiet);

}  // namespace dh
