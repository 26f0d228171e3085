// OpenEXR frames of the renderer (what `densehead render --format exr` writes), one file per frame:
//   R G B A   half   linear radiance, A = coverage (0 background)
//   Z         float  Euclidean distance from the camera centre to the surface, mm; +inf on the background
//   N.X N.Y N.Z half camera-space unit normal: x right, y up, z towards the camera (0 on the background)
// Compression: ZIP by default (lossless); PIZ (lossless wavelet), DWAA (lossy on the half channels, colour
// and normals; Z stays exact) or none on request; attributes: frameIndex (int), time (double, s), coefficients (floatvector, α of the
// frame), coefficientNames (stringvector, when known), phoneme (string, when known), framesPerSecond
// (standard rational, when known), normalSpace and zMeaning (strings documenting the two data layers).
// Channel lookup is by name (EXR stores them sorted).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace dh {

struct ExrFrame {
  int width = 0, height = 0;
  std::vector<float> rgba;    // 4·W·H, rows top to bottom
  std::vector<float> depth;   // W·H (Z), or empty: no Z channel
  std::vector<float> normal;  // 3·W·H (N.X N.Y N.Z), or empty: no N layer
  int frame_index = 0;
  double time = 0.0;  // s
  std::vector<float> coefficients;
  std::vector<std::string> coefficient_names;  // empty: attribute not written
  std::string phoneme;                         // empty: attribute not written
  double fps = 0.0;                            // > 0: framesPerSecond written
  // Filled by read_exr: the channel names found in the file (sorted, as stored).
  std::vector<std::string> channels;
};

enum class ExrCompression { None, Zip, Piz, Dwaa };

// "none", "zip", "piz", "dwaa" (the names write_exr's users are offered); throws dh::Error naming `name`
// and the names expected.
ExrCompression parse_exr_compression(const std::string& name);

struct ExrWriteOptions {
  ExrCompression compression = ExrCompression::Zip;
};

// OpenEXR's own worker threads, which compress a file's blocks of scan lines in parallel (process-wide:
// every later write_exr uses them). threads: as everywhere in the library (0 = all cores, 1 = none extra).
void set_exr_thread_count(int threads);

// Atomic (temporary in the same folder, renamed when complete). Throws dh::Error naming the file.
void write_exr(const std::filesystem::path& path, const ExrFrame& frame, const ExrWriteOptions& options = {});
// Reads what write_exr writes (missing optional channels/attributes stay empty). Throws dh::Error.
ExrFrame read_exr(const std::filesystem::path& path);

}  // namespace dh
