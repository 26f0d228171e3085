// ModelGeometry: everything the engine draws of a dense model as one vertex set, so that one blend
// (mean + Σ α_k Δ_k, shaders/blend.comp.glsl), one normal pass and one draw cover the face and its parts
// (DenseModel::parts: mouth cavity, teeth, eyes, hole patches). The face's vertices come first, in the
// model's order, then each part's. A part vertex that is a face vertex (ModelPart::face_vertex, a hole
// patch's rim) is drawn as that face vertex, so the seam is exact and its normals are shared.
#pragma once

#include <cstdint>
#include <vector>

#include "common/dense_model.h"

namespace dh {

struct ModelGeometry {
  int vertex_count = 0;  // N: the face's V, then every part's vertices
  int mode_count = 0;    // q
  int face_vertex_count = 0, face_triangle_count = 0;  // the face's share (first V vertices, first F triangles)
  std::vector<float> mean;               // 3N, mm
  std::vector<float> modes;              // 3N·q, column-major (3N × q), mm per unit α
  std::vector<std::int32_t> triangles;   // 3·triangles, indices into the N vertices
  // Per vertex, 8 floats (the face pass's surface attributes): u, v, then the albedo (linear RGB) and its
  // source, 1 = the texture at (u, v), 0 = the albedo; then 2 floats of padding.
  std::vector<float> surface;
  static constexpr int kSurfaceFloats = 8;
};

ModelGeometry model_geometry(const DenseModel& model);

}  // namespace dh
