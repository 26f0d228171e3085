// Text to speech in one process, as the player says sentence after sentence (espeak_speech.h).
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "speech/espeak_speech.h"

TEST_CASE("espeak-ng: sentence after sentence in one process, each as said alone") {
  const dh::Speech first = dh::synthesize_speech("Bonjour.");
  // A second and a third sentence (the player's sentence field hung on the second: espeak-ng was started and
  // stopped for each one), then the first again: the same phonemes at the same times, and the same length
  // of audio (espeak-ng's waveform itself varies by a few samples from one saying to the next).
  const dh::Speech second = dh::synthesize_speech("Un mouton.");
  dh::SpeechOptions english;
  english.voice = "en";
  const dh::Speech third = dh::synthesize_speech("Hello there.", english);
  const dh::Speech again = dh::synthesize_speech("Bonjour.");
  CHECK(second.duration() > 0.3);
  CHECK(third.timeline.intervals.size() > 4);
  CHECK(std::abs(again.duration() - first.duration()) < 0.01 * first.duration());
  REQUIRE(again.timeline.intervals.size() == first.timeline.intervals.size());
  for (size_t i = 0; i < first.timeline.intervals.size(); ++i) {
    CHECK(again.timeline.intervals[i].label == first.timeline.intervals[i].label);
    CHECK(again.timeline.intervals[i].start == first.timeline.intervals[i].start);
  }
  // A rate set for one text does not stay for the next.
  dh::SpeechOptions fast;
  fast.words_per_minute = 350;
  CHECK(dh::synthesize_speech("Bonjour.", fast).duration() < 0.8 * first.duration());
  CHECK(std::abs(dh::synthesize_speech("Bonjour.").duration() - first.duration()) < 0.01 * first.duration());
}

TEST_CASE("espeak-ng: its reduced vowels come as the IPA vowels") {
  // « je » and « la »: espeak-ng names their vowels "ə-" and "a-".
  const dh::Speech s = dh::synthesize_speech("Je suis de la fenêtre.");
  bool schwa = false, a = false;
  for (const auto& iv : s.timeline.intervals) {
    CAPTURE(iv.label);
    CHECK(iv.label.back() != '-');
    schwa |= iv.label == "ə";
    a |= iv.label == "a";
  }
  CHECK(schwa);
  CHECK(a);
}
