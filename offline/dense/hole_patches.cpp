// Hole patches (see hole_patches.h).
#include "dense/hole_patches.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/harmonic_extension.h"
#include "common/mesh_normals.h"

namespace dh {
namespace {

struct Patch {
  std::vector<int> face_vertex;       // per patch vertex: the face vertex it copies, −1 for a new one
  std::vector<Eigen::Vector3i> triangles;
};

// Rings from the rim (ring 0, `n` vertices) inwards, each with fewer vertices, then a centre; triangles zip
// consecutive rings. The rim's edges run a → b in the face's triangles, so the patch uses b → a.
Patch patch_topology(const std::vector<int>& loop, int rings) {
  Patch p;
  const int n = static_cast<int>(loop.size());
  std::vector<std::vector<int>> ring(1);
  for (int v : loop) ring[0].push_back(static_cast<int>(p.face_vertex.size())), p.face_vertex.push_back(v);
  for (int k = 1; k < rings; ++k) {
    const int count = std::max(3, static_cast<int>(std::lround(n * double(rings - k) / rings)));
    ring.emplace_back();
    for (int i = 0; i < count; ++i) ring.back().push_back(static_cast<int>(p.face_vertex.size())), p.face_vertex.push_back(-1);
  }
  const int centre = static_cast<int>(p.face_vertex.size());
  p.face_vertex.push_back(-1);
  for (size_t k = 0; k + 1 < ring.size(); ++k) {
    const std::vector<int>& a = ring[k];
    const std::vector<int>& b = ring[k + 1];
    const int na = static_cast<int>(a.size()), nb = static_cast<int>(b.size());
    int i = 0, j = 0;
    while (i < na || j < nb) {
      const bool advance_a = j >= nb || (i < na && (i + 1.0) / na <= (j + 1.0) / nb);
      if (advance_a) p.triangles.emplace_back(a[(i + 1) % na], a[i % na], b[j % nb]), ++i;
      else p.triangles.emplace_back(b[j % nb], b[(j + 1) % nb], a[i % na]), ++j;
    }
  }
  const std::vector<int>& last = ring.back();
  for (size_t i = 0; i < last.size(); ++i) p.triangles.emplace_back(last[(i + 1) % last.size()], last[i], centre);
  return p;
}

// Laplace's equation on the patch's graph (every edge weight 1: the new vertices have no place yet): each
// new vertex the mean of its neighbours; `values` (one row per patch vertex) holds the rim's rows on entry and
// every row on return.
void harmonic_fill(const Patch& p, Eigen::MatrixXd& values) {
  RowMatrixX3i triangles(static_cast<Eigen::Index>(p.triangles.size()), 3);
  for (size_t f = 0; f < p.triangles.size(); ++f) triangles.row(static_cast<Eigen::Index>(f)) = p.triangles[f].transpose();
  std::vector<std::uint8_t> known(p.face_vertex.size());
  for (size_t v = 0; v < known.size(); ++v) known[v] = p.face_vertex[v] >= 0;
  extend_harmonically(triangles, known, nullptr, {}, &values);
}

}  // namespace

HolePatches build_hole_patches(const DenseModel& face, const std::vector<std::vector<int>>& holes) {
  HolePatches r;
  const int q = face.mode_count();
  const bool uvs = face.mean.uvs.rows() == face.vertex_count();
  std::vector<Eigen::MatrixXd> patch_values;  // per patch: position (3), UV (2), modes (3q) per vertex
  std::vector<Patch> patches;
  for (const std::vector<int>& loop : holes) {
    if (loop.size() < 3) continue;
    double perimeter = 0;
    for (size_t i = 0; i < loop.size(); ++i)
      perimeter += (face.mean.positions.row(loop[(i + 1) % loop.size()]) - face.mean.positions.row(loop[i])).norm();
    // Rings about one rim edge apart: a hole's radius is perimeter / 2π, an edge perimeter / n.
    const int rings = std::clamp(static_cast<int>(std::lround(loop.size() / (2 * 3.14159))), 1, 6);
    Patch p = patch_topology(loop, rings);
    Eigen::MatrixXd values = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(p.face_vertex.size()), 5 + 3 * q);
    for (size_t v = 0; v < p.face_vertex.size(); ++v) {
      const int f = p.face_vertex[v];
      if (f < 0) continue;
      values.block<1, 3>(v, 0) = face.mean.positions.row(f).cast<double>();
      if (uvs) values.block<1, 2>(v, 3) = face.mean.uvs.row(f).cast<double>();
      for (int k = 0; k < q; ++k) values.block<1, 3>(v, 5 + 3 * k) = face.position_modes.block<3, 1>(3 * f, k).cast<double>().transpose();
    }
    harmonic_fill(p, values);
    patches.push_back(std::move(p));
    patch_values.push_back(std::move(values));
  }
  // One part holding every patch.
  Eigen::Index V = 0, F = 0;
  for (const Patch& p : patches) V += static_cast<Eigen::Index>(p.face_vertex.size()), F += static_cast<Eigen::Index>(p.triangles.size());
  ModelPart& part = r.part;
  part.name = "hole_patches";
  part.mesh.positions.resize(V, 3);
  part.mesh.triangles.resize(F, 3);
  if (uvs) part.mesh.uvs.resize(V, 2);
  part.albedo = RowMatrixX3f::Constant(V, 3, 0.55f);  // untextured fallback; the face's texture is used
  part.position_modes.resize(3 * V, q);
  Eigen::Index v0 = 0, f0 = 0;
  for (size_t i = 0; i < patches.size(); ++i) {
    const Patch& p = patches[i];
    const Eigen::MatrixXd& x = patch_values[i];
    for (Eigen::Index v = 0; v < x.rows(); ++v) {
      part.mesh.positions.row(v0 + v) = x.block<1, 3>(v, 0).cast<float>();
      if (uvs) part.mesh.uvs.row(v0 + v) = x.block<1, 2>(v, 3).cast<float>();
      for (int k = 0; k < q; ++k) part.position_modes.block<3, 1>(3 * (v0 + v), k) = x.block<1, 3>(v, 5 + 3 * k).transpose().cast<float>();
      part.face_vertex.push_back(p.face_vertex[v]);
      r.new_vertices += p.face_vertex[v] < 0;
    }
    for (const Eigen::Vector3i& t : p.triangles) part.mesh.triangles.row(f0++) = (t.array() + static_cast<int>(v0)).matrix().transpose();
    v0 += x.rows();
  }
  // The rim's own rows are the face's, bit for bit (they were copied through double, which is exact).
  part.mesh.normals = vertex_normals(part.mesh.positions, part.mesh.triangles);
  part.normal_modes = secant_normal_modes(part.mesh.positions, part.mesh.triangles, part.position_modes, face.sigma, 1);
  r.holes = static_cast<int>(patches.size());
  char line[120];
  std::snprintf(line, sizeof line, "holes: %d closed by smooth patches (%d new vertices)", r.holes, r.new_vertices);
  r.message = line;
  return r;
}

}  // namespace dh
