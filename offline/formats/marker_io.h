// Marker-sequence files: C3D (read/write), TRC (read/write), CSV (read). All produce one MarkerSequence
// in mm. Every reader throws dh::Error naming the file, the place (byte offset or line) and what was
// expected; no reader crashes or allocates more than the file could hold.
#pragma once

#include <filesystem>

#include "common/marker_sequence.h"

namespace dh {

enum class C3dStorage { Float, ScaledInt16 };

struct C3dWriteOptions {
  C3dStorage storage = C3dStorage::Float;
  float int16_scale = 0.01f;  // mm per integer step when storage = ScaledInt16
};

MarkerSequence read_c3d(const std::filesystem::path& path);
void write_c3d(const std::filesystem::path& path, const MarkerSequence& markers,
               const C3dWriteOptions& options = {});

MarkerSequence read_trc(const std::filesystem::path& path);
void write_trc(const std::filesystem::path& path, const MarkerSequence& markers);

// frame,time,<label>_x,<label>_y,<label>_z,…  (empty or NaN = missing)
MarkerSequence read_marker_csv(const std::filesystem::path& path);

// Chooses the reader by extension (.c3d, .trc, .csv); throws dh::Error for any other.
MarkerSequence read_markers(const std::filesystem::path& path);

}  // namespace dh
