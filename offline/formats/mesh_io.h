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

// OBJ: one vertex per `v` line, in file order; polygons split as fans (0,i,i+1); per-corner UVs from vt
// into corner_uvs, `uvs`/`normals` from each vertex's first corner (zeros for a vertex no face uses); V
// flipped to top-down (1 − v); the first material's map_Kd loaded when present (an error if missing).
Mesh read_obj(const std::filesystem::path& path);
// PLY: vertex x y z (any scalar type), nx ny nz, u v | s t | texture_u texture_v | texture_s texture_t;
// face vertex_indices | vertex_index lists (fans) and per-corner `texcoord` lists; v flipped (1 − v), as
// PLY's v points up; `comment TextureFile x.png` loaded from beside the file. Other elements skipped.
Mesh read_ply(const std::filesystem::path& path);
// glTF 2.0, .gltf or .glb: the first primitive of the first mesh (TRIANGLES), POSITION, NORMAL,
// TEXCOORD_0 (any component type, normalized or not), indices of any unsigned type or none, and the
// material's base colour texture. Positions in the file's units.
Mesh read_gltf_mesh(const std::filesystem::path& path);

// Chooses the reader by extension (.obj, .ply, .gltf, .glb).
Mesh read_mesh(const std::filesystem::path& path);

struct PlyWriteOptions {
  bool binary = true;  // binary_little_endian, else ascii
};
// Writes positions, normals, per-vertex UVs (as `u v`, v flipped back), per-corner UVs (as MeshLab's
// `texcoord` face list) and, when the mesh has a texture, the texture as PNG beside it, named after
// mesh.texture_name with the extension .png (`comment TextureFile NAME.png`). Atomic, both files.
void write_ply(const std::filesystem::path& path, const Mesh& mesh, const PlyWriteOptions& options = {});

Image read_image(const std::filesystem::path& path);                    // PNG or JPEG, any channel count
void write_png(const std::filesystem::path& path, const Image& image);  // atomic

// In-memory forms (glTF embeds its texture). `name` is what errors call the data (file or "image 0").
Image decode_image(std::span<const std::uint8_t> bytes, const std::string& name);  // PNG or JPEG
std::vector<std::uint8_t> encode_png(const Image& image);  // throws dh::Error on an inconsistent Image

}  // namespace dh
