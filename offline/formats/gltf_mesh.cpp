// glTF 2.0 (.gltf text or .glb binary) mesh read through tinygltf: the first primitive of the first mesh,
// with its base colour texture. Checks of container and accessors are in gltf_access.cpp.
#include <algorithm>
#include <cctype>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/gltf_access.h"
#include "formats/mesh_io.h"

namespace dh {

Mesh read_gltf_mesh(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string bytes = read_file_bytes(path);
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  // A .gltf that is really binary (or the other way round) is read by its content.
  const bool binary = bytes.size() >= 4 ? bytes.compare(0, 4, "glTF") == 0 : ext == ".glb";
  if (ext == ".glb" && !binary) throw file_error(file, "byte 0", "wrong magic, expected 'glTF'");
  const std::string base_dir = path.has_parent_path() ? path.parent_path().string() : ".";
  const tinygltf::Model model = gltf::load_model(
      std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), binary, base_dir, file);
  if (model.meshes.empty() || model.meshes[0].primitives.empty())
    throw file_error(file, "meshes", "no mesh with a primitive, expected at least one");
  return gltf::read_primitive(model, model.meshes[0].primitives[0], file);
}

}  // namespace dh
