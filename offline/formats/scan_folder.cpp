#include "formats/scan_folder.h"

#include <algorithm>
#include <cctype>
#include <set>

#include "common/error.h"
#include "formats/mesh_io.h"

namespace dh {

std::vector<LabelledScan> read_scan_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw file_error(dir.string(), "", "is not a folder of scans");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext == ".ply" || ext == ".obj" || ext == ".glb" || ext == ".gltf") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw file_error(dir.string(), "", "no scans (.ply, .obj, .glb, .gltf) in this folder");
  std::vector<LabelledScan> scans;
  std::set<std::string> seen;
  for (const auto& f : files) {
    const std::string label = f.stem().string();
    if (!seen.insert(label).second)
      throw file_error(f.string(), "", "a second scan labelled '" + label + "' (labels are file stems)");
    LabelledScan s;
    s.label = label;
    s.file = f;
    s.mesh = read_mesh(f);
    if (s.mesh.triangle_count() == 0) throw file_error(f.string(), "", "the scan has no triangles");
    scans.push_back(std::move(s));
  }
  return scans;
}

}  // namespace dh
