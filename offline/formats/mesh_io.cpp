// read_mesh: the reader chosen by file extension.
#include <algorithm>
#include <cctype>

#include "common/error.h"
#include "formats/mesh_io.h"

namespace dh {

Mesh read_mesh(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".obj") return read_obj(path);
  if (ext == ".ply") return read_ply(path);
  if (ext == ".gltf" || ext == ".glb") return read_gltf_mesh(path);
  throw Error(path.string() + ": unknown mesh format '" + ext + "', expected .obj, .ply, .gltf or .glb");
}

}  // namespace dh
