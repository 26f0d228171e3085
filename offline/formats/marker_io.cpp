// read_markers: the one entry point that picks the marker reader from the file's extension.
#include "formats/marker_io.h"

#include <algorithm>
#include <cctype>
#include <string>

#include "common/error.h"

namespace dh {

MarkerSequence read_markers(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension == ".c3d") return read_c3d(path);
  if (extension == ".trc") return read_trc(path);
  if (extension == ".csv") return read_marker_csv(path);
  throw file_error(path.string(), "",
                   "unknown marker file type \"" + extension + "\", expected .c3d, .trc or .csv");
}

}  // namespace dh
