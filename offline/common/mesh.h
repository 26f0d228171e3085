// Mesh: the one in-memory form of a triangle mesh, whatever file it came from (OBJ, PLY, glTF).
// Vertex count and order are exactly the file's: dense correspondence depends on it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace dh {

using RowMatrixX3f = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatrixX2f = Eigen::Matrix<float, Eigen::Dynamic, 2, Eigen::RowMajor>;
using RowMatrixX3i = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

// 8-bit image, rows top to bottom, `channels` interleaved (3 = RGB, 4 = RGBA).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<std::uint8_t> pixels;  // width × height × channels
  bool empty() const { return pixels.empty(); }
};

struct Mesh {
  RowMatrixX3f positions;  // V × 3, mm unless a reader says otherwise
  RowMatrixX3i triangles;  // F × 3, indices into positions, counter-clockwise = front
  RowMatrixX3f normals;    // V × 3 unit normals, or 0 rows when the file has none
  RowMatrixX2f uvs;        // V × 2 texture coordinates, V top-down (glTF convention), or 0 rows
  // Per-corner UVs (3F × 2, corner c of triangle f at row 3f+c) when the file has them (OBJ vt, PLY
  // texcoord lists); `uvs` then holds, per vertex, the UV of its first corner. 0 rows otherwise.
  RowMatrixX2f corner_uvs;
  Image texture;             // colour map, empty when none
  std::string texture_name;  // file name the texture came from or goes to, e.g. "a.png"

  int vertex_count() const { return static_cast<int>(positions.rows()); }
  int triangle_count() const { return static_cast<int>(triangles.rows()); }
};

}  // namespace dh
