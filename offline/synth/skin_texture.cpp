#include "synth/skin_texture.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "synth/marker_layout.h"
#include "synth/random.h"

namespace dh {

namespace {

// Smooth 3-D value noise in [-1, 1] on a lattice of `cell` mm, hashed from the seed.
double value_noise(const Eigen::Vector3d& p, double cell, std::uint64_t seed) {
  const Eigen::Vector3d q = p / cell;
  const Eigen::Vector3d f = q.array().floor();
  const Eigen::Vector3d u = q - f;
  const Eigen::Vector3d s = u.array() * u.array() * (3.0 - 2.0 * u.array());
  auto lattice = [&](int x, int y, int z) {
    std::uint64_t h = seed ^ (static_cast<std::uint64_t>(x) * 0x9E3779B185EBCA87ull) ^
                      (static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full) ^
                      (static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ull);
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDull;
    h ^= h >> 33;
    return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;
  };
  const int x = static_cast<int>(f.x()), y = static_cast<int>(f.y()), z = static_cast<int>(f.z());
  double c[2][2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) c[i][j][k] = lattice(x + i, y + j, z + k);
  auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double x00 = lerp(c[0][0][0], c[1][0][0], s.x()), x10 = lerp(c[0][1][0], c[1][1][0], s.x());
  const double x01 = lerp(c[0][0][1], c[1][0][1], s.x()), x11 = lerp(c[0][1][1], c[1][1][1], s.x());
  return lerp(lerp(x00, x10, s.y()), lerp(x01, x11, s.y()), s.z());
}

double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double u = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + u * ab - p).norm();
}

}  // namespace

namespace {

// The skin's colour at a point of the neutral face (mm): skin tone with noise, redder lips inside their
// outline, brows, painted markers.
class SkinPainter {
 public:
  SkinPainter(const FaceBasis& face, const MarkerLayout& layout, const SkinTextureOptions& options)
      : layout_(layout), options_(options), seed_(options.seed ^ Rng::hash("skin texture")) {
    const LipLandmarks& lips = ict_lip_landmarks();
    for (int v : lips.upper_outer) lip_polygon_.emplace_back(face.neutral(v, 0), face.neutral(v, 1));
    for (auto it = lips.lower_outer.rbegin() + 1; it + 1 != lips.lower_outer.rend(); ++it)
      lip_polygon_.emplace_back(face.neutral(*it, 0), face.neutral(*it, 1));
    lip_front_z_ = face.neutral(lips.upper_outer.front(), 2) - 8.0;
    const std::vector<int>& brow = ict_brow_landmarks();
    for (std::size_t i = 0; i + 1 < brow.size(); ++i)
      if (i != 4 && brow[i] < face.vertex_count() && brow[i + 1] < face.vertex_count())  // 17–21 and 22–26
        brow_segments_.push_back({face.neutral.row(brow[i]).cast<double>().transpose(),
                                  face.neutral.row(brow[i + 1]).cast<double>().transpose()});
  }

  // > 0 inside the lips' outline (frontal view), mm.
  double lip_depth(const Eigen::Vector3d& p) const {
    double d = 1e30;
    bool inside = false;
    const Eigen::Vector2d q = p.head<2>();
    for (std::size_t i = 0, j = lip_polygon_.size() - 1; i < lip_polygon_.size(); j = i++) {
      const Eigen::Vector2d a = lip_polygon_[j], b = lip_polygon_[i], ab = b - a;
      const double u = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      d = std::min(d, (a + u * ab - q).norm());
      if ((a.y() > q.y()) != (b.y() > q.y()) && q.x() < a.x() + (q.y() - a.y()) / (b.y() - a.y()) * ab.x())
        inside = !inside;
    }
    if (p.z() < lip_front_z_ - 17.0) return -1e30;  // the inner lip, not what lies behind the mouth
    return inside ? d : -d;
  }

  // near_markers: the markers that can touch p.
  void colour_at(const Eigen::Vector3d& p, std::uint8_t* rgb, const std::vector<int>& near_markers) const {
    // Skin: base tone with low- and mid-frequency variation and fine pores.
    const double n = 0.6 * value_noise(p, 18.0, seed_) + 0.3 * value_noise(p, 5.0, seed_ + 1) +
                     0.25 * value_noise(p, 0.9, seed_ + 2);
    double r = 222 + 10 * n, g = 170 + 9 * n, b = 148 + 8 * n;
    const double redness = 0.5 * value_noise(p, 12.0, seed_ + 3) + 0.5;  // cheeks a little redder in places
    r += 6 * redness;
    g -= 4 * redness;
    // Lips: redder, soft 1.2 mm border.
    const double lip = std::clamp(0.5 + lip_depth(p) / 2.4, 0.0, 1.0);
    if (lip > 0) {
      const double ln = 0.15 * value_noise(p, 1.5, seed_ + 4);
      r = (1 - lip) * r + lip * (188 + 20 * ln);
      g = (1 - lip) * g + lip * (92 + 10 * ln);
      b = (1 - lip) * b + lip * (96 + 10 * ln);
    }
    // Brows: dark, hair-like streaks within ~5 mm of the brow line.
    double brow_d = 1e30;
    for (const auto& [a, c] : brow_segments_) brow_d = std::min(brow_d, segment_distance(p, a, c));
    const double brow_w =
        std::clamp((6.0 - brow_d) / 2.5, 0.0, 1.0) * (0.75 + 0.25 * value_noise(p, 0.6, seed_ + 5));
    if (brow_w > 0) {
      r = (1 - brow_w) * r + brow_w * 92;
      g = (1 - brow_w) * g + brow_w * 66;
      b = (1 - brow_w) * b + brow_w * 52;
    }
    // Painted markers: white dots with a thin soft edge.
    for (int m : near_markers) {
      const double d = (layout_.neutral.row(m).cast<double>().transpose() - p).norm();
      const double w = std::clamp((options_.marker_radius_mm - d) / 0.3 + 0.5, 0.0, 1.0);
      if (w > 0) {
        r = (1 - w) * r + w * 246;
        g = (1 - w) * g + w * 246;
        b = (1 - w) * b + w * 242;
      }
    }
    rgb[0] = static_cast<std::uint8_t>(std::clamp(std::lround(r), 0l, 255l));
    rgb[1] = static_cast<std::uint8_t>(std::clamp(std::lround(g), 0l, 255l));
    rgb[2] = static_cast<std::uint8_t>(std::clamp(std::lround(b), 0l, 255l));
  }

 private:
  const MarkerLayout& layout_;
  const SkinTextureOptions& options_;
  const std::uint64_t seed_;
  std::vector<Eigen::Vector2d> lip_polygon_;
  double lip_front_z_ = 0;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> brow_segments_;
};

// Paints the texels of ICT triangle f (its UVs mapped by `uv_transform` into the W × W image).
void paint_triangle(const FaceBasis& face, const MarkerLayout& layout, const SkinTextureOptions& options,
                    const SkinPainter& painter, int f, float scale, const Eigen::Vector4f& uv_transform,
                    Image& img, std::vector<int>& near) {
  const int W = img.width;
  Eigen::Vector2d t[3];
  Eigen::Vector3d P[3];
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector2f uv = face.corner_uvs.row(3 * f + j);
    t[j] = Eigen::Vector2d((uv.x() * scale + uv_transform[2]) * W, (uv.y() * scale + uv_transform[3]) * W);
    P[j] = face.neutral.row(face.triangles(f, j)).cast<double>().transpose();
  }
  // Markers that can touch this triangle.
  const Eigen::Vector3d c = (P[0] + P[1] + P[2]) / 3.0;
  const double radius =
      std::max({(P[0] - c).norm(), (P[1] - c).norm(), (P[2] - c).norm()}) + options.marker_radius_mm + 0.5;
  near.clear();
  for (int m = 0; m < layout.marker_count(); ++m)
    if ((layout.neutral.row(m).cast<double>().transpose() - c).norm() < radius) near.push_back(m);
  const double area = (t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x();
  if (std::abs(area) < 1e-12) return;
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min({t[0].x(), t[1].x(), t[2].x()}))));
  const int x1 = std::min(W - 1, static_cast<int>(std::ceil(std::max({t[0].x(), t[1].x(), t[2].x()}))));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min({t[0].y(), t[1].y(), t[2].y()}))));
  const int y1 = std::min(W - 1, static_cast<int>(std::ceil(std::max({t[0].y(), t[1].y(), t[2].y()}))));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const Eigen::Vector2d q(x + 0.5, y + 0.5);
      // Barycentrics; a texel slightly outside (half a texel) still counts, to close gaps between triangles.
      const double l1 = ((q - t[0]).x() * (t[2] - t[0]).y() - (q - t[0]).y() * (t[2] - t[0]).x()) / area;
      const double l2 = ((t[1] - t[0]).x() * (q - t[0]).y() - (t[1] - t[0]).y() * (q - t[0]).x()) / area;
      const double l0 = 1 - l1 - l2;
      if (std::min({l0, l1, l2}) < -0.02) continue;
      const Eigen::Vector3d p = l0 * P[0] + l1 * P[1] + l2 * P[2];
      painter.colour_at(p, &img.pixels[(static_cast<std::size_t>(y) * W + x) * 3], near);
    }
}

}  // namespace

SkinTexture make_skin_texture(const FaceBasis& face, const MarkerLayout& layout,
                              const SkinTextureOptions& options) {
  SkinTexture out;
  const int W = options.size;
  Image& img = out.image;
  img.width = img.height = W;
  img.channels = 3;
  img.pixels.assign(static_cast<std::size_t>(W) * W * 3, 0);

  // UV box of the face, with a margin; the texture covers it.
  const Eigen::Vector2f lo = face.corner_uvs.colwise().minCoeff(), hi = face.corner_uvs.colwise().maxCoeff();
  const float span =
      std::max(hi.x() - lo.x(), hi.y() - lo.y()) * (1.0f + 2.0f * static_cast<float>(options.margin));
  const Eigen::Vector2f centre = 0.5f * (lo + hi);
  const float scale = 1.0f / span;
  out.uv_transform = Eigen::Vector4f(scale, scale, 0.5f - centre.x() * scale, 0.5f - centre.y() * scale);

  // Background (outside every UV triangle): plain skin, so filtering at island borders stays skin-coloured.
  for (std::size_t i = 0; i < img.pixels.size(); i += 3) {
    img.pixels[i] = 222;
    img.pixels[i + 1] = 170;
    img.pixels[i + 2] = 148;
  }
  std::vector<int> near;
  const SkinPainter painter(face, layout, options);
  for (int f = 0; f < face.triangle_count(); ++f)
    paint_triangle(face, layout, options, painter, f, scale, out.uv_transform, img, near);
  return out;
}

}  // namespace dh
