#include "speech/espeak_speech.h"

#include <espeak-ng/speak_lib.h>

#include <cstring>
#include <mutex>
#include <string>

#include "common/error.h"
#include "formats/phoneme_io.h"

namespace dh {

namespace {

struct Collected {
  std::vector<std::int16_t> samples;
  std::vector<std::pair<int, std::string>> phonemes;  // audio position (ms), IPA name
};

// espeak-ng's state is global, so is the synthesis being collected (a block of audio may come without any
// event, hence without the user data pointer).
Collected* current = nullptr;

int collect(short* wav, int count, espeak_EVENT* events) {
  for (espeak_EVENT* e = events; e && e->type != espeakEVENT_LIST_TERMINATED; ++e)
    if (e->type == espeakEVENT_PHONEME)
      current->phonemes.emplace_back(e->audio_position, std::string(e->id.string, strnlen(e->id.string, 8)));
  if (wav && count > 0) current->samples.insert(current->samples.end(), wav, wav + count);
  return 0;  // continue
}

// espeak-ng started once for the process and stopped at its end: started and stopped again for each text, its
// second espeak_Synchronize never returns (espeak-ng 1.51; the player's sentence field hung on its second
// sentence). Its sample rate, or 0 where it could not start.
int espeak_sample_rate() {
  static const struct Engine {
    int rate = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, nullptr,
                                 espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_PHONEME_IPA);
    ~Engine() {
      if (rate > 0) espeak_Terminate();
    }
  } engine;
  return engine.rate;
}

std::mutex espeak_mutex;  // its state is global: one text at a time

}  // namespace

Speech synthesize_speech(const std::string& text, const SpeechOptions& options) {
  const std::lock_guard<std::mutex> lock(espeak_mutex);
  const int rate = espeak_sample_rate();
  if (rate <= 0) throw Error("espeak-ng could not start (is espeak-ng-data installed?)");
  if (espeak_SetVoiceByName(options.voice.c_str()) != EE_OK)
    throw Error("espeak-ng has no voice '" + options.voice + "' (try fr, en, en-us, de, es)");
  // Every setting each time: they outlast the text they were set for.
  espeak_SetParameter(espeakRATE, options.words_per_minute > 0 ? options.words_per_minute : espeakRATE_NORMAL,
                      0);
  espeak_SetSynthCallback(collect);
  Collected collected;
  current = &collected;
  const bool ok = espeak_Synth(text.c_str(), text.size() + 1, 0, POS_CHARACTER, 0, espeakCHARS_UTF8, nullptr,
                               nullptr) == EE_OK &&
                  espeak_Synchronize() == EE_OK;
  current = nullptr;
  if (!ok) throw Error("espeak-ng failed to synthesize the text");
  Speech speech;
  speech.sample_rate = rate;
  speech.samples = std::move(collected.samples);
  speech.timeline.source = "espeak-ng";
  const auto& p = collected.phonemes;
  for (size_t k = 0; k < p.size(); ++k) {
    const double start = p[k].first * 1e-3;
    const double end = k + 1 < p.size() ? p[k + 1].first * 1e-3 : speech.duration();
    std::string label = normalise_silence(p[k].second);
    // espeak-ng writes its reduced vowels with a '-' after the IPA ("a-" in « la », "ə-" in « je »): no IPA
    // symbol, and the viseme tables know the vowels (« de la » took the silence shape on its /a/).
    if (label.size() > 1 && label.back() == '-') label.pop_back();
    if (label.empty() || label.front() == '(' || !(end > start)) continue;
    if (!speech.timeline.intervals.empty() && start < speech.timeline.intervals.back().end) continue;
    speech.timeline.intervals.push_back({start, end, label, 0});
  }
  if (speech.samples.empty() || speech.timeline.intervals.empty())
    throw Error("espeak-ng produced no speech for the text");
  speech.timeline.end = speech.duration();  // the audio's trailing silence belongs to the timeline
  return speech;
}

}  // namespace dh
