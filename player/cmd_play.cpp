// densehead play: the real-time player. A window (GLFW, Vulkan swapchain, Dear ImGui) with the dense head
// blended and rendered on the GPU every frame by the same engine as `render`, sliders for every mode,
// transport (play, scrub, step, speed, A–B loop) over a track with its phoneme strip, audio in sync, a
// sentence field, camera presets, and a script mode for tests and demos.
//
//   densehead play --model model.glb [--track t.csv | --phonemes f.TextGrid | --text "…" --lang fr]
//                  [--audio a.wav] [--compare other.csv] [--script FILE] [--width W --height H] [--vsync on|off]
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "command.h"
#include "common/error.h"
#include "formats/dense_model_io.h"
#include "formats/phoneme_io.h"
#include "formats/wav_io.h"
#include "play_app.h"
#include "play_script.h"
#include "play_session.h"
#include "track/coarticulation.h"
#include "track/track_csv.h"
#include "track/viseme_table.h"
#include "track_helpers.h"

namespace {

namespace fs = std::filesystem;

struct Args {
  std::string model, track, phonemes, text, lang, audio, compare, script, tier = "phones", visemes;
  std::string vsync = "on", antialiasing = "auto";
  int width = 1280, height = 720, msaa = 4;
  bool validate = false, quiet = false;
};

// The track the player starts with (none: the sliders pose the face), and the audio that goes with it.
void load_track(const Args& args, const dh::DenseModel& model, dh::PlaySession& session, fs::path& audio) {
  if (!args.track.empty()) {
    dh::Track track = dh::read_track_csv(args.track);
    // A CSV names no audio; `say` writes UTT.wav beside UTT.csv, so that is the track's own.
    const fs::path beside = fs::path(args.track).replace_extension(".wav");
    if (track.audio.empty() && fs::is_regular_file(beside)) track.audio = beside;
    if (!track.audio.empty() && audio.empty()) audio = track.audio;
    session.set_track(std::move(track), args.track);
  } else if (!args.phonemes.empty()) {
    const fs::path table_path = dh::viseme_table_path(args.visemes.empty() ? (args.lang.empty() ? "fr" : args.lang) : args.visemes);
    const dh::VisemeTable table = dh::read_viseme_table(table_path);
    const auto targets = dh::class_targets(table, model.visemes, args.model);
    const dh::PhonemeTimeline timeline = dh::read_phoneme_timeline(args.phonemes, args.tier);
    dh::CoarticulationResult result = dh::coarticulate(timeline, table, targets, model.mode_names);
    dh::warn_unknown_phonemes(result, args.phonemes, table_path);
    const fs::path beside = fs::path(args.phonemes).replace_extension(".wav");  // UTT.TextGrid -> UTT.wav
    if (audio.empty() && fs::is_regular_file(beside)) audio = beside;
    session.set_track(std::move(result.track), args.phonemes);
  }
}

std::function<int()> setup(CLI::App& app) {
  auto args = std::make_shared<Args>();
  app.description(
      "The real-time player: a window with the dense head rendered on the GPU every frame, sliders for every\n"
      "mode (±3 sigma), viseme buttons, playback of a track (play/pause, scrub, step, speed 0.1x-2x, A-B loop)\n"
      "with its phoneme strip and audio in sync, a sentence field (--lang), camera presets incl. a mouth\n"
      "close-up, and --script for tests and demos (commands: see README). Needs a display (or Xvfb).");
  app.add_option("--model", args->model, "Dense model (model.glb from `densehead build`)")->required();
  auto* track = app.add_option("--track", args->track, "Coefficient track (CSV time,<modes>[,phoneme])");
  auto* phonemes = app.add_option("--phonemes", args->phonemes, "Phoneme timeline (.TextGrid, .lab, .pho, .csv)")
                       ->excludes(track);
  app.add_option("--text", args->text, "A sentence to say at start (espeak-ng; needs --lang)")
      ->excludes(track)
      ->excludes(phonemes);
  app.add_option("--lang", args->lang, "Language of --text and of the sentence field: fr or en")
      ->check(CLI::IsMember({"fr", "en"}));
  app.add_option("--tier", args->tier, "TextGrid tier of --phonemes")->capture_default_str();
  app.add_option("--visemes", args->visemes, "Viseme table for --phonemes (default: --lang's, else fr)");
  app.add_option("--audio", args->audio,
                 "WAV played in sync with the track (default: the WAV beside it with its name, UTT.csv -> "
                 "UTT.wav, as `say` writes them)");
  app.add_option("--compare", args->compare, "A second track (e.g. a learner's) compared with the first");
  app.add_option("--script", args->script,
                 "Run the commands of FILE (one per line; the README's Scripts, under the player)");
  app.add_option("--width", args->width, "Window width")->check(CLI::Range(16, 16384))->capture_default_str();
  app.add_option("--height", args->height, "Window height")->check(CLI::Range(16, 16384))->capture_default_str();
  app.add_option("--vsync", args->vsync, "Wait for the display's refresh (off: as fast as it renders)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--aa", args->antialiasing, "Anti-aliasing: auto (FXAA on a CPU device, else MSAA), msaa, fxaa, none")
      ->check(CLI::IsMember({"auto", "msaa", "fxaa", "none"}))
      ->capture_default_str();
  app.add_option("--msaa", args->msaa, "Samples per pixel with --aa msaa")->check(CLI::Range(1, 64))->capture_default_str();
  app.add_flag("--validate", args->validate, "Vulkan validation layer on; any message fails the run (exit 1)");
  app.add_flag("-q,--quiet", args->quiet, "No device line or notices on stderr");
  return [args]() {
    if (!args->text.empty() && args->lang.empty()) throw dh::Error("play: --text needs --lang (fr or en)");
    if (!args->compare.empty() && args->track.empty() && args->phonemes.empty() && args->text.empty())
      throw dh::Error("play: --compare needs the track it is compared with (--track, --phonemes or --text)");
    dh::PlayerOptions options;
    if (!args->script.empty()) {  // checked whole before the window opens
      options.script = dh::read_script(args->script);
      options.script_source = args->script;
    }
    const dh::DenseModel model = dh::read_dense_model_glb(args->model);
    if (model.mode_count() == 0) throw dh::file_error(args->model, "", "the model has no dense modes");
    dh::PlaySession session(model);
    fs::path audio = args->audio;
    if (!audio.empty() && !fs::is_regular_file(audio)) throw dh::Error(args->audio + ": cannot open the audio file");
    load_track(*args, model, session, audio);
    if (!args->compare.empty()) {
      session.set_compare_track(dh::read_track_csv(args->compare), args->compare);
      if (!session.comparison_note().empty())
        std::fprintf(stderr, "densehead: warning: %s: %s\n", args->compare.c_str(),
                     session.comparison_note().c_str());
    }
    options.width = args->width;
    options.height = args->height;
    options.vsync = args->vsync == "on";
    options.antialiasing = dh::parse_antialiasing(args->antialiasing);
    options.msaa = args->msaa;
    options.validate = args->validate;
    options.quiet = args->quiet;
    options.lang = args->lang;
    if (!audio.empty()) options.audio = dh::read_wav(audio);  // a bad file fails here, before the window
    options.initial_text = args->text;
    return dh::run_player(model, session, options);
  };
}

const dh::CommandRegistration registration{
    {"play", "The real-time player: window, sliders, playback with audio, phoneme strip, compare", 65, setup}};

}  // namespace
