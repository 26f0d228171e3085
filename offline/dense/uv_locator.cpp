// The inverse of a scan's UV map (see uv_locator.h).
#include "dense/uv_locator.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace dh {
namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace

int UvLocator::cell(double texels, int size) const {
  return std::clamp(static_cast<int>(texels / size * grid_), 0, grid_ - 1);
}

UvLocator::UvLocator(const RowMatrixX3f& positions, const RowMatrixX3i& triangles, const RowMatrixX2f& uvs,
                     const RowMatrixX2f& corner_uvs, int width, int height)
    : positions_(positions), triangles_(triangles) {
  const int F = static_cast<int>(triangles.rows());
  grid_ = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(F))), 128, 1024);
  const bool per_corner = corner_uvs.rows() == 3 * F;
  if (!per_corner && uvs.rows() != positions.rows()) return;
  uv_.resize(F);
  area_per_texel_.assign(F, 0);
  std::vector<double> ratio;
  for (int f = 0; f < F; ++f) {
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector2f uv =
          per_corner ? Eigen::Vector2f(corner_uvs.row(3 * f + j)) : Eigen::Vector2f(uvs.row(triangles(f, j)));
      uv_[f][j] = Eigen::Vector2d(uv.x() * width, uv.y() * height);
    }
    const double uv_area = std::abs(cross(uv_[f][1] - uv_[f][0], uv_[f][2] - uv_[f][0])) / 2;
    const Eigen::Vector3d a = corner(f, 0), b = corner(f, 1), c = corner(f, 2);
    const double area = (b - a).cross(c - a).norm() / 2;
    if (uv_area > 1e-12 && area > 0) area_per_texel_[f] = area / uv_area, ratio.push_back(area / uv_area);
  }
  if (ratio.empty()) return;
  std::nth_element(ratio.begin(), ratio.begin() + ratio.size() / 2, ratio.end());
  const double typical = ratio[ratio.size() / 2];
  // The cells' lists in one array (cell c's triangles at cell_start_[c] … cell_start_[c + 1]), in triangle
  // order: counted first, then filled (a list per cell costs an allocation per cell at 100 k triangles).
  auto for_each_cell = [&](int f, auto&& visit) {
    const Eigen::Vector2d lo = uv_[f][0].cwiseMin(uv_[f][1]).cwiseMin(uv_[f][2]);
    const Eigen::Vector2d hi = uv_[f][0].cwiseMax(uv_[f][1]).cwiseMax(uv_[f][2]);
    const int x0 = cell(lo.x(), width), x1 = cell(hi.x(), width), y0 = cell(lo.y(), height),
              y1 = cell(hi.y(), height);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) visit(static_cast<size_t>(y) * grid_ + x);
  };
  auto usable = [&](int f) { return area_per_texel_[f] >= 0.02 * typical; };  // not across a seam
  cell_start_.assign(static_cast<size_t>(grid_) * grid_ + 1, 0);
  for (int f = 0; f < F; ++f)
    if (usable(f)) for_each_cell(f, [&](size_t c) { ++cell_start_[c + 1]; });
  for (size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_triangles_.resize(cell_start_.back());
  std::vector<int> filled(cell_start_.begin(), cell_start_.end() - 1);
  for (int f = 0; f < F; ++f)
    if (usable(f)) for_each_cell(f, [&](size_t c) { cell_triangles_[filled[c]++] = f; });
  width_ = width, height_ = height;
}

bool UvLocator::locate(const Eigen::Vector2d& q, Eigen::Vector3d* point, double* texel_area, int* triangle,
                       Eigen::Vector3d* barycentric) const {
  if (width_ == 0) return false;
  const size_t c = static_cast<size_t>(cell(q.y(), height_)) * grid_ + cell(q.x(), width_);
  for (int i = cell_start_[c]; i < cell_start_[c + 1]; ++i) {
    const int f = cell_triangles_[i];
    const std::array<Eigen::Vector2d, 3>& t = uv_[f];
    // q = t0 + s (t1 − t0) + r (t2 − t0).
    const double area = cross(t[1] - t[0], t[2] - t[0]);
    const double s = cross(q - t[0], t[2] - t[0]) / area, r = cross(t[1] - t[0], q - t[0]) / area;
    if (s < -1e-9 || r < -1e-9 || s + r > 1 + 1e-9) continue;
    *point = (1 - s - r) * corner(f, 0) + s * corner(f, 1) + r * corner(f, 2);
    *texel_area = area_per_texel_[f];
    *triangle = f;
    if (barycentric) *barycentric = {1 - s - r, s, r};
    return true;
  }
  return false;
}

}  // namespace dh
