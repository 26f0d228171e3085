// PhonemeTimeline: what a forced aligner (Montreal Forced Aligner, Praat), a synthesiser (espeak-ng) or a
// hand-made list says was spoken when. Readers: formats/phoneme_io.h; turned into a coefficient track by the
// viseme table and dominance blending (track/coarticulation.h).
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

namespace dh {

struct PhonemeInterval {
  double start = 0, end = 0;  // seconds, start < end
  std::string label;          // the phoneme as written in the file (UTF-8, trimmed); "" = silence
  std::size_t line = 0;       // 1-based line of the file where the interval is (0 when not from a file)
};

struct PhonemeTimeline {
  std::vector<PhonemeInterval> intervals;  // sorted, not overlapping (gaps allowed: silence)
  // Seconds: where the recording ends, its trailing silence included (a TextGrid tier's xmax, a last
  // `sil` row's end); the last interval's end when it is not later.
  double end = 0;
  std::string tier;    // TextGrid: the tier read; else empty
  std::string source;  // the file, for messages
};

// Where the timeline ends: its recording's end or its last interval's, whichever is later (0 when empty).
inline double timeline_end(const PhonemeTimeline& timeline) {
  return timeline.intervals.empty() ? timeline.end : std::max(timeline.end, timeline.intervals.back().end);
}

}  // namespace dh
