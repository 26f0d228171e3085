// One vertex set for the face and its parts (see model_geometry.h).
#include "model_geometry.h"

#include <algorithm>

#include "common/error.h"

namespace dh {

ModelGeometry model_geometry(const DenseModel& model) {
  ModelGeometry g;
  const int V = model.vertex_count(), q = model.mode_count();
  g.face_vertex_count = V;
  g.face_triangle_count = model.mean.triangle_count();
  g.mode_count = q;
  g.vertex_count = V;
  for (const ModelPart& part : model.parts) {
    if (part.position_modes.rows() != 3 * part.vertex_count() || part.position_modes.cols() != q)
      throw Error("engine: part '" + part.name + "' has modes of " + std::to_string(part.position_modes.rows()) + " × " +
                  std::to_string(part.position_modes.cols()) + ", expected 3V × " + std::to_string(q));
    g.vertex_count += part.vertex_count();
  }
  const size_t N = static_cast<size_t>(g.vertex_count);

  // Mean and modes: the face's columns, then each part's rows of the same column.
  g.mean.reserve(3 * N);
  g.mean.insert(g.mean.end(), model.mean.positions.data(), model.mean.positions.data() + 3 * V);
  for (const ModelPart& part : model.parts)
    g.mean.insert(g.mean.end(), part.mesh.positions.data(), part.mesh.positions.data() + 3 * part.vertex_count());
  g.modes.resize(3 * N * q);
  for (int k = 0; k < q; ++k) {
    float* out = g.modes.data() + 3 * N * k;
    out = std::copy_n(model.position_modes.col(k).data(), 3 * V, out);
    for (const ModelPart& part : model.parts) out = std::copy_n(part.position_modes.col(k).data(), 3 * part.vertex_count(), out);
  }

  // Triangles: a part's indices offset past the vertices before it, or remapped to the face vertex.
  g.triangles.assign(model.mean.triangles.data(), model.mean.triangles.data() + 3 * model.mean.triangle_count());
  int offset = V;
  for (const ModelPart& part : model.parts) {
    for (Eigen::Index f = 0; f < part.mesh.triangles.rows(); ++f)
      for (int c = 0; c < 3; ++c) {
        const int v = part.mesh.triangles(f, c);
        const int face = part.face_vertex.empty() ? -1 : part.face_vertex[v];
        g.triangles.push_back(face >= 0 ? face : offset + v);
      }
    offset += part.vertex_count();
  }

  // Surface attributes: the face textured (its UVs, or zeros), parts by their UVs or their albedo.
  g.surface.assign(N * ModelGeometry::kSurfaceFloats, 0.0f);
  auto set = [&](size_t v, float u, float w, const Eigen::Vector3f& albedo, float textured) {
    float* s = &g.surface[v * ModelGeometry::kSurfaceFloats];
    s[0] = u, s[1] = w, s[2] = albedo.x(), s[3] = albedo.y(), s[4] = albedo.z(), s[5] = textured;
  };
  const bool face_uvs = model.mean.uvs.rows() == V;
  for (int v = 0; v < V; ++v)
    set(v, face_uvs ? model.mean.uvs(v, 0) : 0.0f, face_uvs ? model.mean.uvs(v, 1) : 0.0f, Eigen::Vector3f::Zero(), 1.0f);
  size_t at = V;
  for (const ModelPart& part : model.parts) {
    const bool uvs = part.mesh.uvs.rows() == part.vertex_count();
    const bool albedo = part.albedo.rows() == part.vertex_count();
    for (int v = 0; v < part.vertex_count(); ++v, ++at)
      set(at, uvs ? part.mesh.uvs(v, 0) : 0.0f, uvs ? part.mesh.uvs(v, 1) : 0.0f,
          albedo ? Eigen::Vector3f(part.albedo.row(v).transpose()) : Eigen::Vector3f::Constant(0.5f), uvs ? 1.0f : 0.0f);
  }
  return g;
}

}  // namespace dh
