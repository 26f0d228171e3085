#include "dense/marker_dots.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>

#include "dense/ray_caster.h"
#include "dense/uv_locator.h"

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
  const UvLocator uv(scan.positions, scan.triangles, scan.uvs, scan.corner_uvs, scan.texture.width,
                     scan.texture.height);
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
