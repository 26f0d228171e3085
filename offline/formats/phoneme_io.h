// Phoneme timeline readers (common/phoneme_timeline.h), chosen by extension by read_phoneme_timeline:
//
// - Praat TextGrid (.TextGrid): long and short text forms (any mix: only the numbers, "texts" and <flags>
// count;
//   `!` comments and `[n]` are skipped, as Praat does), UTF-8 (BOM optional) or UTF-16 LE/BE with BOM, `""`
//   inside a text is one quote. The interval tier is chosen by name: `tier` exactly, or `<speaker> - tier`
//   (Montreal Forced Aligner's multi-speaker tiers); default "phones". A point tier (TextTier) is refused.
// - HTK label (.lab): `start end label [score …]` per line, times in 100 ns units.
// - MBROLA (.pho): `phoneme duration_ms [position% F0]…` per line (pitch targets ignored), `;` comments; the
//   intervals follow each other from t = 0.
// - CSV (.csv): `start,end,phoneme` per line in seconds; an optional header line `start,end,phoneme`.
//
// Silence: the labels "", "sil", "sp", "spn" (MFA), "_" (MBROLA), "#" become "" (silence) and are dropped;
// where the recording ends, its trailing silence included, is kept as PhonemeTimeline::end. Every reader
// checks the timeline: at least one interval, start < end, sorted, no overlap (a shared boundary is fine);
// errors name the file, the line and what was expected (dh::Error).
#pragma once

#include <filesystem>
#include <string>

#include "common/phoneme_timeline.h"

namespace dh {

PhonemeTimeline read_textgrid(const std::filesystem::path& path, const std::string& tier = "phones");
PhonemeTimeline read_htk_lab(const std::filesystem::path& path);
PhonemeTimeline read_mbrola_pho(const std::filesystem::path& path);
PhonemeTimeline read_phoneme_csv(const std::filesystem::path& path);

// By extension (case-insensitive): .TextGrid, .lab, .pho, .csv; `tier` is used for TextGrids only.
PhonemeTimeline read_phoneme_timeline(const std::filesystem::path& path, const std::string& tier = "phones");

// The label as silence ("") when it is one of the silence labels above, else trimmed.
std::string normalise_silence(const std::string& label);

// Throws dh::Error "FILE: at line L: …" for an empty timeline, start >= end, unsorted or overlapping
// intervals (tolerance 1 µs), or non-finite times.
void check_timeline(const PhonemeTimeline& timeline);

// Writes the timeline in the format its extension names (as read_phoneme_timeline): TextGrid (tier
// "phones"), HTK .lab (times rounded to 100 ns), MBROLA .pho (durations in ms, gaps as `_` pauses, from
// t = 0), CSV `start,end,phoneme` (shortest exact numbers). Silence is not written (gaps), but for a trailing
// one up to timeline.end (a `sil` row, a `_` pause, the TextGrid's xmax). Atomic.
void write_phoneme_timeline(const std::filesystem::path& path, const PhonemeTimeline& timeline);

// Writes a TextGrid (long text form, UTF-8) with one interval tier `tier`; gaps become empty intervals.
// Atomic. xmax = the last interval's end unless `xmax` is larger.
void write_textgrid(const std::filesystem::path& path, const PhonemeTimeline& timeline,
                    const std::string& tier, double xmax = 0);

}  // namespace dh
