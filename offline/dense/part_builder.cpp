// PartBuilder (see part_builder.h).
#include "dense/part_builder.h"

#include <Eigen/Geometry>

#include "common/mesh_normals.h"

namespace dh {

int PartBuilder::add(const Eigen::Vector3d& position, const Eigen::Vector3f& albedo) {
  positions_.push_back(position);
  albedo_.push_back(albedo);
  return static_cast<int>(positions_.size()) - 1;
}

void PartBuilder::triangle(int a, int b, int c) { triangles_.emplace_back(a, b, c); }

void PartBuilder::orient_outward(int first) {
  double volume = 0;  // 6 × the signed volume enclosed (divergence theorem)
  for (size_t f = first; f < triangles_.size(); ++f) {
    const Eigen::Vector3i& t = triangles_[f];
    volume += positions_[t[0]].dot(positions_[t[1]].cross(positions_[t[2]]));
  }
  if (volume < 0)
    for (size_t f = first; f < triangles_.size(); ++f) std::swap(triangles_[f][1], triangles_[f][2]);
}

ModelPart PartBuilder::finish(const std::string& name) const {
  ModelPart part;
  part.name = name;
  const Eigen::Index V = vertex_count(), F = triangle_count();
  part.mesh.positions.resize(V, 3);
  part.albedo.resize(V, 3);
  for (Eigen::Index v = 0; v < V; ++v) {
    part.mesh.positions.row(v) = positions_[v].cast<float>().transpose();
    part.albedo.row(v) = albedo_[v].transpose();
  }
  part.mesh.triangles.resize(F, 3);
  for (Eigen::Index f = 0; f < F; ++f) part.mesh.triangles.row(f) = triangles_[f].transpose();
  part.mesh.normals = vertex_normals(part.mesh.positions, part.mesh.triangles);
  return part;
}

}  // namespace dh
