// Coefficient track as CSV, the format `densehead sparse --coefficients`, `densehead track` write and
// `densehead render --track` reads:
//
//   time,mode1,mode2,…,modeq[,phoneme]
//   0.000000,0.12,-3.4,…[,a]
//
// Header: `time`, one column per mode (any names; they become Track::mode_names), optionally `phoneme` last.
// One row per frame: time in seconds (finite, strictly increasing), q finite numbers, the phoneme (UTF-8,
// empty = silence). Blank lines are skipped; a final line break is optional.
#pragma once

#include <filesystem>

#include "track/track.h"

namespace dh {

// Throws dh::Error "FILE: at line L[, column C]: what was expected" on any malformed input.
Track read_track_csv(const std::filesystem::path& path);

// Atomic (common/atomic_file.h). Numbers in their shortest exact form (std::to_chars): reading the file
// back gives the same doubles (times) and floats (coefficients).
// Throws dh::Error for a track that fails check_track or a phoneme holding a comma, quote or line break.
void write_track_csv(const std::filesystem::path& path, const Track& track);

}  // namespace dh
