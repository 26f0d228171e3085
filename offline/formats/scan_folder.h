// A folder of viseme scans (the input of `densehead build`): every *.ply, *.obj, *.glb, *.gltf in it, one
// scan per file, labelled by its file stem ("a.ply" is the scan of /a/).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "common/mesh.h"

namespace dh {

struct LabelledScan {
  std::string label;           // file stem, e.g. "a"
  std::filesystem::path file;  // for messages
  Mesh mesh;                   // scanner coordinates
};

// The scans sorted by label; throws dh::Error for a missing folder, an empty one, two files with the same
// stem, or an unreadable scan (the reader's message names the file).
std::vector<LabelledScan> read_scan_folder(const std::filesystem::path& dir);

}  // namespace dh
