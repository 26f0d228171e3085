// Mesh files: OBJ (tinyobjloader), PLY (ascii, binary little/big endian), glTF/GLB (tinygltf) read; PLY
// write; PNG/JPEG images (stb). Vertex count and order are kept exactly as in the file. Every reader
// throws dh::Error naming the file, the place and what was expected.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "common/mesh.h"

namespace dh {

Mesh read_obj(const std::filesystem::path& path);  // flips V to top-down; loads map_Kd when present
Mesh read_ply(const std::filesystem::path& path);  // loads `comment TextureFile x.png` when present
Mesh read_gltf_mesh(const std::filesystem::path& path);  // .gltf or .glb, first mesh primitive

// Chooses the reader by extension (.obj, .ply, .gltf, .glb).
Mesh read_mesh(const std::filesystem::path& path);

struct PlyWriteOptions {
  bool binary = true;  // binary_little_endian, else ascii
};
// Writes positions, normals, per-vertex UVs (as `u v`) and, when the mesh has a texture, the texture as
// PNG beside it (`comment TextureFile <mesh.texture_name>`). Atomic.
void write_ply(const std::filesystem::path& path, const Mesh& mesh, const PlyWriteOptions& options = {});

Image read_image(const std::filesystem::path& path);                // PNG or JPEG, any channel count
void write_png(const std::filesystem::path& path, const Image& image);  // atomic

// In-memory forms (glTF embeds its texture). `name` is what errors call the data (file or "image 0").
Image decode_image(std::span<const std::uint8_t> bytes, const std::string& name);  // PNG or JPEG
std::vector<std::uint8_t> encode_png(const Image& image);  // throws dh::Error on an inconsistent Image

}  // namespace dh
