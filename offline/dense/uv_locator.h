// Where texture-space points lie on a scan: the inverse of its UV map (issue 13: the painted dots found in
// the texture, and the texture slide's matches, are points of the texture first).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "common/mesh.h"

namespace dh {

// A uniform grid over the texture of the triangles' UV boxes. Triangles that span a UV seam (per-vertex UVs
// interpolated across an island border) cover far more of the texture than their size on the surface says,
// and are left out.
class UvLocator {
 public:
  // positions V × 3 (any frame: the located points are in it), triangles F × 3, UVs per vertex (V × 2) or
  // per corner (3F × 2, used when it has 3F rows), in 0..1 over a width × height texture. Keeps references
  // to positions and triangles.
  UvLocator(const RowMatrixX3f& positions, const RowMatrixX3i& triangles, const RowMatrixX2f& uvs,
            const RowMatrixX2f& corner_uvs, int width, int height);

  // The scan point at texture point q (texels), with the surface area one texel covers there (scan
  // units²); false when no triangle's UVs hold q. `barycentric`, when given, gets the point's weights.
  bool locate(const Eigen::Vector2d& q, Eigen::Vector3d* point, double* texel_area, int* triangle,
              Eigen::Vector3d* barycentric = nullptr) const;

  Eigen::Vector3d corner(int f, int j) const {
    return positions_.row(triangles_(f, j)).cast<double>().transpose();
  }
  // Triangle f's corners in texels.
  const std::array<Eigen::Vector2d, 3>& uv(int f) const { return uv_[f]; }

 private:
  int cell(double texels, int size) const;

  const RowMatrixX3f& positions_;
  const RowMatrixX3i& triangles_;
  std::vector<std::array<Eigen::Vector2d, 3>> uv_;  // per triangle, its corners in texels
  std::vector<double> area_per_texel_;              // per triangle: its surface area per texel (scan units²)
  int grid_ = 128;  // cells per side: more for a finer mesh, so a cell holds a few triangles
  std::vector<int> cell_start_;      // grid² + 1: where each cell's triangles begin in cell_triangles_
  std::vector<int> cell_triangles_;  // the triangles whose UV bounds touch each cell, cell after cell
  int width_ = 0, height_ = 0;
};

}  // namespace dh
