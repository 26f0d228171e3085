// densehead say: text to speech (libespeak-ng) and the head's track for it: UTT.wav, UTT.TextGrid (the
// phoneme timeline espeak-ng reports, tier "phones") and UTT.csv (the track, through the viseme table of the
// language and dominance blending, as `densehead track` makes it), optionally --embed OUT.glb.
//
//   densehead say --model model.glb --text "Bonjour, je suis une tête parlante." --lang fr --out UTT [--voice
//   NAME] [--rate WPM]
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "command.h"
#include "common/error.h"
#include "formats/dense_model_io.h"
#include "formats/phoneme_io.h"
#include "speech/espeak_speech.h"
#include "track/coarticulation.h"
#include "track/viseme_table.h"
#include "track_helpers.h"

namespace {

namespace fs = std::filesystem;

std::function<int()> setup(CLI::App& app) {
  struct Args {
    std::string model, text, lang = "fr", out, voice, visemes, embed;
    int rate = 0;
    double fps = 120;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  app.description(
      "Text to speech with libespeak-ng and the model's track for it: writes OUT.wav (16-bit mono), "
      "OUT.TextGrid\n"
      "(espeak-ng's phonemes, IPA, tier phones; opens in Praat) and OUT.csv (the track: viseme table of "
      "--lang,\n"
      "Cohen-Massaro blending, as `densehead track`), running to the end of the audio.");
  app.add_option("--model", args->model, "Dense model (model.glb from `densehead build`)")->required();
  app.add_option("--text", args->text, "What to say (UTF-8)")->required();
  app.add_option("--lang", args->lang, "Language: fr or en (selects the voice and the viseme table)")
      ->check(CLI::IsMember({"fr", "en"}))
      ->capture_default_str();
  app.add_option("--out", args->out, "Output prefix: OUT.wav, OUT.TextGrid, OUT.csv")->required();
  app.add_option("--voice", args->voice, "espeak-ng voice (default: the language, e.g. fr, en-us)");
  app.add_option("--rate", args->rate, "Speaking rate, words per minute (80-450; default the voice's)")
      ->check(CLI::Range(80, 450));
  app.add_option("--fps", args->fps, "Track frames per second")
      ->check(CLI::Range(1.0, 10000.0))
      ->capture_default_str();
  app.add_option("--visemes", args->visemes, "Viseme table (default: the language's bundled one)");
  app.add_option("--embed", args->embed, "Also write the model with the track as a glTF animation (OUT.glb)")
      ->check(dh::file_extension(".glb"));
  app.add_flag("-q,--quiet", args->quiet, "No summary on stdout");
  return [args]() {
    const fs::path folder = fs::absolute(args->out).parent_path();
    if (!fs::is_directory(folder))
      throw dh::Error("--out " + args->out + ": folder '" + folder.string() + "' does not exist");
    const dh::DenseModel model = dh::read_dense_model_glb(args->model);
    if (model.mode_count() == 0) throw dh::file_error(args->model, "", "the model has no dense modes");
    dh::SpeechOptions speech_options;
    speech_options.voice = args->voice.empty() ? args->lang : args->voice;
    speech_options.words_per_minute = args->rate;
    dh::SpokenTrack spoken = dh::spoken_track(model, args->model, args->text, speech_options,
                                              args->visemes.empty() ? args->lang : args->visemes, args->fps);
    const dh::Speech& speech = spoken.speech;
    dh::CoarticulationResult& result = spoken.result;
    result.track.audio = args->out + ".wav";

    // All three (four with --embed) are renamed into place together, once every one is written.
    dh::StagedOutputs outputs;
    dh::write_wav(outputs.stage(args->out + ".wav"), speech.samples, speech.sample_rate);
    dh::write_textgrid(outputs.stage(args->out + ".TextGrid"), speech.timeline, "phones", speech.duration());
    dh::write_track_outputs(outputs, args->out + ".csv", args->embed, model, result.track, args->quiet);
    if (!args->quiet)
      std::printf(
          "wrote %s.wav (%.3f s at %d Hz), %s.TextGrid (%zu phonemes), %s.csv (%d frames at %g frames/s)\n",
          args->out.c_str(), speech.duration(), speech.sample_rate, args->out.c_str(),
          speech.timeline.intervals.size(), args->out.c_str(), result.track.frame_count(), args->fps);
    return 0;
  };
}

const dh::CommandRegistration registration{
    {"say", "Text to speech (espeak-ng) -> OUT.wav, OUT.TextGrid and the track OUT.csv", 55, setup}};

}  // namespace
