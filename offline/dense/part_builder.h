// PartBuilder: how the head parts (mouth_interior.h, eyeballs.h, hole_patches.h) put their meshes together,
// vertex by vertex with its colour, then triangles, into a ModelPart.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/dense_model.h"

namespace dh {

class PartBuilder {
 public:
  int add(const Eigen::Vector3d& position, const Eigen::Vector3f& albedo);  // the new vertex's index
  void triangle(int a, int b, int c);  // counter-clockwise = front
  void quad(int a, int b, int c, int d) { triangle(a, b, c), triangle(a, c, d); }
  int vertex_count() const { return static_cast<int>(positions_.size()); }
  int triangle_count() const { return static_cast<int>(triangles_.size()); }
  // Flips triangles [first, end) when they enclose a negative volume: a closed piece then faces outwards.
  void orient_outward(int first);
  // The part: positions, triangles, area-weighted normals, albedo; no modes (the caller adds them).
  ModelPart finish(const std::string& name) const;

 private:
  std::vector<Eigen::Vector3d> positions_;
  std::vector<Eigen::Vector3f> albedo_;
  std::vector<Eigen::Vector3i> triangles_;
};

}  // namespace dh
