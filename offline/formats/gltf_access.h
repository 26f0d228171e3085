// Internal to offline/formats: the checked parts of reading glTF shared by the mesh reader (gltf_mesh.cpp)
// and the model reader (dense_model_io.cpp). tinygltf parses the JSON and fetches buffers; it does not
// check that an accessor's bytes lie inside its buffer, so every read here does, and names the accessor.
#pragma once

#include <tiny_gltf.h>

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/mesh.h"

namespace dh::gltf {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The two chunks of a .glb, checked against the container rules (magic, version 2, total length = file
// size, chunk lengths inside the file, JSON first). `bin` is empty when the file has no BIN chunk.
struct GlbChunks {
  std::string_view json;
  std::span<const std::uint8_t> bin;
};
GlbChunks split_glb(std::span<const std::uint8_t> bytes, const std::string& file);

// Parses .gltf (text) or .glb bytes with tinygltf, images decoded by our stb reader (size-checked).
// `base_dir` resolves external buffers and images.
tinygltf::Model load_model(std::span<const std::uint8_t> bytes, bool binary, const std::string& base_dir,
                           const std::string& file);

// Accessor `index` as count × components floats (normalized integers mapped to [0,1] or [-1,1] as the
// glTF spec says, other integers converted). Throws naming `file` and `what` when the accessor is absent,
// has another element type, is sparse, or its bytes fall outside its buffer view or buffer; with
// `finite` also on NaN/Inf.
RowMatrixXf read_floats(const tinygltf::Model& model, int index, int components, const std::string& file,
                        const std::string& what, bool finite = true);

// Index accessor (UNSIGNED_BYTE/SHORT/INT scalars), each checked < vertex_count.
std::vector<std::int32_t> read_indices(const tinygltf::Model& model, int index, int vertex_count,
                                       const std::string& file, const std::string& what);

// The mesh of one primitive (mode TRIANGLES): POSITION, NORMAL, TEXCOORD_0, indices (or none = 0,1,2…),
// the base colour texture. Positions are whatever the file's units are.
Mesh read_primitive(const tinygltf::Model& model, const tinygltf::Primitive& primitive,
                    const std::string& file);

}  // namespace dh::gltf
