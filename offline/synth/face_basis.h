// FaceBasis: the ICT-FaceKit face area as a linear blendshape model, the ground-truth face of the sample
// dataset. A face with shape weights w (S) is
//     X(w) = neutral + Σ_k w_k · delta_k          (V × 3, mm, head frame = ICT coordinates × 10)
// and a surface point given as (triangle f, barycentrics b) is  Σ_j b_j · X(w)[triangles(f, j)].
//
// The bundled asset `assets/ict-face/ict_face_basis.bin` (made by assets/make_assets.py, layout in
// assets/ATTRIBUTION.md) holds the neutral, the triangles (ICT quads split (a b c d) -> (a b c), (a c d),
// the split tinyobjloader makes), per-corner UVs (V top-down) and the S mouth shapes' deltas.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "common/mesh.h"

namespace dh {

struct FaceBasis {
  RowMatrixX3f neutral;                  // V × 3, mm
  RowMatrixX3i triangles;                // F × 3
  RowMatrixX2f corner_uvs;               // 3F × 2, corner c of triangle f at row 3f + c (V top-down)
  std::vector<std::string> shape_names;  // S ICT names ("jawOpen", "mouthSmile_L", …)
  std::vector<RowMatrixX3f> deltas;      // S × (V × 3), mm

  int vertex_count() const { return static_cast<int>(neutral.rows()); }
  int triangle_count() const { return static_cast<int>(triangles.rows()); }
  int shape_count() const { return static_cast<int>(shape_names.size()); }
  int shape_index(const std::string& name) const;  // -1 when absent

  // X(w): V × 3 deformed vertex positions for S weights.
  RowMatrixX3f deformed(std::span<const float> weights) const;
  // Σ_j b_j X[triangles(f, j)] on given deformed vertices.
  Eigen::Vector3f surface_point(const RowMatrixX3f& vertices, int triangle, const Eigen::Vector3f& bary) const;
  Eigen::Vector2f surface_uv(int triangle, const Eigen::Vector3f& bary) const;
  // Per vertex, the largest displacement |delta_k(v)| over all shapes (mm): 0 = rigid.
  Eigen::VectorXf max_displacement() const;
};

// Reads the binary asset. Throws dh::Error naming the file, the byte offset and what was expected.
FaceBasis load_face_basis(const std::filesystem::path& path);
// Writes the same layout (the truth folder carries a copy so it is self-contained). Atomic.
void write_face_basis(const std::filesystem::path& path, const FaceBasis& face);

// The assets folder: $DENSEHEAD_ASSETS when set, else `fallback` (callers pass <source dir>/assets).
std::filesystem::path default_assets_dir(const std::filesystem::path& fallback);

}  // namespace dh
