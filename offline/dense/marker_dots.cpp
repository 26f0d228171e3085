#include "dense/marker_dots.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>

#include "dense/ray_caster.h"

namespace dh {
namespace {

// The texels that pass the colour test (W × H, 1 = paint).
std::vector<std::uint8_t> paint_mask(const Image& image, const MarkerDotOptions& options) {
  const int W = image.width, H = image.height, C = image.channels;
  std::vector<std::uint8_t> paint(static_cast<std::size_t>(W) * H, 0);
  if (C < 3) return paint;
  for (int i = 0; i < W * H; ++i) {
    const std::uint8_t* p = &image.pixels[static_cast<std::size_t>(i) * C];
    const int lo = std::min({p[0], p[1], p[2]}), hi = std::max({p[0], p[1], p[2]});
    paint[i] = lo >= options.min_channel && hi - lo <= options.max_spread;
  }
  return paint;
}

// Where texture-space points lie on the scan: a uniform grid over the texture of the triangles' UV boxes.
// Triangles that span a UV seam (per-vertex UVs interpolated across an island border) cover far more of
// the texture than their size on the surface says, and are left out.
class UvLocator {
 public:
  UvLocator(const Mesh& scan, int width, int height) : scan_(scan), cells_(kGrid * kGrid) {
    const int F = scan.triangle_count();
    uv_.resize(F);
    area_per_texel_.assign(F, 0);
    std::vector<double> ratio;
    for (int f = 0; f < F; ++f) {
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector2f uv = scan.corner_uvs.rows() == 3 * F ? Eigen::Vector2f(scan.corner_uvs.row(3 * f + j))
                                                                   : Eigen::Vector2f(scan.uvs.row(scan.triangles(f, j)));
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
    for (int f = 0; f < F; ++f) {
      if (area_per_texel_[f] < 0.02 * typical) continue;  // stretched across a seam (or degenerate)
      Eigen::Vector2d lo = uv_[f][0].cwiseMin(uv_[f][1]).cwiseMin(uv_[f][2]);
      Eigen::Vector2d hi = uv_[f][0].cwiseMax(uv_[f][1]).cwiseMax(uv_[f][2]);
      const int x0 = cell(lo.x(), width), x1 = cell(hi.x(), width), y0 = cell(lo.y(), height), y1 = cell(hi.y(), height);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) cells_[y * kGrid + x].push_back(f);
    }
    width_ = width, height_ = height;
  }

  // The scan point at texture point q (texels), with the surface area one texel covers there (scan
  // units²); false when no triangle's UVs hold q.
  bool locate(const Eigen::Vector2d& q, Eigen::Vector3d* point, double* texel_area, int* triangle) const {
    if (width_ == 0) return false;
    for (int f : cells_[cell(q.y(), height_) * kGrid + cell(q.x(), width_)]) {
      const std::array<Eigen::Vector2d, 3>& t = uv_[f];
      // q = t0 + s (t1 − t0) + r (t2 − t0).
      const double area = cross(t[1] - t[0], t[2] - t[0]);
      const double s = cross(q - t[0], t[2] - t[0]) / area, r = cross(t[1] - t[0], q - t[0]) / area;
      if (s < -1e-9 || r < -1e-9 || s + r > 1 + 1e-9) continue;
      *point = (1 - s - r) * corner(f, 0) + s * corner(f, 1) + r * corner(f, 2);
      *texel_area = area_per_texel_[f];
      *triangle = f;
      return true;
    }
    return false;
  }

  Eigen::Vector3d corner(int f, int j) const { return scan_.positions.row(scan_.triangles(f, j)).cast<double>().transpose(); }

 private:
  static constexpr int kGrid = 128;
  static double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
  static int cell(double texels, int size) {
    return std::clamp(static_cast<int>(texels / size * kGrid), 0, kGrid - 1);
  }

  const Mesh& scan_;
  std::vector<std::array<Eigen::Vector2d, 3>> uv_;  // per triangle, its corners in texels
  std::vector<double> area_per_texel_;              // per triangle: its surface area per texel (scan units²)
  std::vector<std::vector<int>> cells_;
  int width_ = 0, height_ = 0;
};

// A blob on the surface: its area-weighted centroid and normal, its area (scan units²) and the share of its
// texels that landed on the scan.
struct SurfaceBlob {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
  double area = 0, mapped = 0;
};

SurfaceBlob map_blob(const std::vector<int>& texels, int width, const UvLocator& uv) {
  SurfaceBlob b;
  int on = 0;
  for (int i : texels) {
    Eigen::Vector3d p;
    double a;
    int f;
    if (!uv.locate(Eigen::Vector2d(i % width + 0.5, i / width + 0.5), &p, &a, &f)) continue;
    ++on;
    b.centroid += a * p;
    b.area += a;
    b.normal += a * (uv.corner(f, 1) - uv.corner(f, 0)).cross(uv.corner(f, 2) - uv.corner(f, 0)).normalized();
  }
  b.mapped = static_cast<double>(on) / static_cast<double>(texels.size());
  if (b.area > 0) b.centroid /= b.area, b.normal.normalize();
  return b;
}

// Blobs closer than `distance` joined (a dot split by a UV seam), areas summed.
std::vector<SurfaceBlob> merge_split_blobs(std::vector<SurfaceBlob> blobs, double distance, int* merged) {
  std::vector<SurfaceBlob> out;
  for (SurfaceBlob& b : blobs) {
    auto same = std::find_if(out.begin(), out.end(),
                             [&](const SurfaceBlob& o) { return (o.centroid - b.centroid).norm() < distance; });
    if (same == out.end()) {
      out.push_back(b);
      continue;
    }
    const double total = same->area + b.area;
    same->centroid = (same->area * same->centroid + b.area * b.centroid) / total;
    same->normal = (same->area * same->normal + b.area * b.normal).normalized();
    same->area = total;
    ++*merged;
  }
  return out;
}

}  // namespace

std::vector<std::vector<int>> paint_blobs(const Image& image, const MarkerDotOptions& options) {
  const int W = image.width, H = image.height;
  std::vector<std::uint8_t> paint = paint_mask(image, options);
  std::vector<std::vector<int>> blobs;
  std::vector<int> stack;
  for (int start = 0; start < W * H; ++start) {
    if (!paint[start]) continue;
    std::vector<int>& blob = blobs.emplace_back();
    paint[start] = 0;
    stack.assign(1, start);
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      blob.push_back(i);
      const int x = i % W, y = i / W;
      const int next[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
      for (const auto& n : next)
        if (n[0] >= 0 && n[0] < W && n[1] >= 0 && n[1] < H && paint[n[1] * W + n[0]]) {
          paint[n[1] * W + n[0]] = 0;
          stack.push_back(n[1] * W + n[0]);
        }
    }
  }
  return blobs;
}

MarkerDots detect_marker_dots(const Mesh& scan, double units_per_mm, const MarkerDotOptions& options) {
  MarkerDots dots;
  const int F = scan.triangle_count();
  const bool has_uvs = scan.corner_uvs.rows() == 3 * F || scan.uvs.rows() == scan.vertex_count();
  if (scan.texture.empty() || scan.texture.channels < 3 || !has_uvs || F == 0) {
    dots.points.resize(0, 3), dots.normals.resize(0, 3);
    return dots;
  }
  const UvLocator uv(scan, scan.texture.width, scan.texture.height);
  const std::vector<std::vector<int>> blobs = paint_blobs(scan.texture, options);
  dots.blobs = static_cast<int>(blobs.size());
  std::vector<SurfaceBlob> on_surface;
  for (const std::vector<int>& texels : blobs) {
    const SurfaceBlob b = map_blob(texels, scan.texture.width, uv);
    if (b.area == 0 || b.mapped < options.min_mapped)
      ++dots.off_surface;
    else
      on_surface.push_back(b);
  }
  const double unit2 = units_per_mm * units_per_mm;
  std::vector<SurfaceBlob> merged = merge_split_blobs(on_surface, options.merge_mm * units_per_mm, &dots.merged);

  const RayCaster rays(scan.positions, scan.triangles);
  std::vector<SurfaceBlob> kept;
  for (const SurfaceBlob& b : merged) {
    const double area_mm2 = b.area / unit2;
    if (area_mm2 < options.min_area_mm2 || area_mm2 > options.max_area_mm2) {
      ++dots.wrong_size;
      continue;
    }
    // Looking out along the dot's normal from 1 mm above it (the scan's noise stays below).
    const Eigen::Vector3f origin = (b.centroid + units_per_mm * b.normal).cast<float>();
    const float reach = static_cast<float>(std::max(0.0, options.hidden_mm - 1.0) * units_per_mm);
    if (reach > 0 && std::isfinite(rays.intersect(origin, b.normal.cast<float>(), reach))) {
      ++dots.hidden;
      continue;
    }
    kept.push_back(b);
  }
  const Eigen::Index D = static_cast<Eigen::Index>(kept.size());
  dots.points.resize(D, 3), dots.normals.resize(D, 3);
  for (Eigen::Index k = 0; k < D; ++k) {
    dots.points.row(k) = kept[k].centroid.transpose();
    dots.normals.row(k) = kept[k].normal.transpose();
    dots.area_mm2.push_back(kept[k].area / unit2);
  }
  return dots;
}

}  // namespace dh
