// Text to speech with libespeak-ng (no MBROLA voices needed): the audio and the phoneme timeline that goes
// with it, from espeak-ng's phoneme events (IPA names; each phoneme starts at its event's audio position and
// lasts until the next; pauses `_` are silence; language-switch markers such as `(en)` are dropped).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/phoneme_timeline.h"
#include "formats/wav_io.h"  // write_wav: Speech::samples as 16-bit mono WAV

namespace dh {

struct SpeechOptions {
  std::string voice = "fr";  // an espeak-ng voice or language name: fr, en, en-us, de, …
  int words_per_minute = 0;  // 0 = the voice's default (espeak-ng: 175); 80-450
};

struct Speech {
  std::vector<std::int16_t> samples;  // mono PCM
  int sample_rate = 22050;            // Hz
  PhonemeTimeline timeline;           // silences dropped; times in s from the start of the audio
  double duration() const { return static_cast<double>(samples.size()) / sample_rate; }
};

// Throws dh::Error when espeak-ng cannot start (its data not found), the voice is unknown, or the text gives
// no speech. Texts from several threads are said one after the other (espeak-ng has global state).
Speech synthesize_speech(const std::string& text, const SpeechOptions& options = {});

}  // namespace dh
