// Eyeballs behind the eye openings (see eyeballs.h).
#include "dense/eyeballs.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "common/mesh_normals.h"
#include "dense/face_depth.h"
#include "dense/part_builder.h"

namespace dh {
namespace {

// The smallest retreat s ≥ 0 of the centre c − s·g (g the gaze) that puts every rim point at least
// `radius` away (bisection: the nearest rim point's distance grows with s once the centre is behind them).
double retreat(const std::vector<Eigen::Vector3d>& rim, const Eigen::Vector3d& c, const Eigen::Vector3d& g, double radius) {
  auto clear = [&](double s) {
    for (const Eigen::Vector3d& p : rim)
      if ((p - (c - s * g)).norm() < radius) return false;
    return true;
  };
  double lo = 0, hi = 2 * radius;
  if (clear(lo)) return 0;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (clear(mid) ? hi : lo) = mid;
  }
  return hi;
}

// Sclera, limbal ring, iris (with radial streaks) and pupil by the angle from the gaze axis.
Eigen::Vector3f eye_colour(double radial_mm, double azimuth, const EyeballOptions& o) {
  const Eigen::Vector3f sclera(0.72f, 0.68f, 0.63f), pupil(0.012f, 0.01f, 0.01f), limbus(0.035f, 0.025f, 0.02f);
  if (radial_mm <= o.pupil_radius_mm) return pupil;
  if (radial_mm >= o.iris_radius_mm + 0.6) return sclera;
  if (radial_mm >= o.iris_radius_mm - 0.5) return limbus;
  const float streak = 0.8f + 0.35f * float(std::pow(std::sin(9.0 * azimuth) * std::cos(5.0 * azimuth + 1.0), 2));
  const float t = float((radial_mm - o.pupil_radius_mm) / (o.iris_radius_mm - o.pupil_radius_mm));
  return o.iris_colour * streak * (1.25f - 0.5f * t);
}

// A UV sphere whose pole looks along the gaze; rings placed so that the pupil's and the iris's edges fall
// on rings (vertex colours are interpolated across a triangle).
void add_eyeball(PartBuilder& b, const Eigen::Vector3d& centre, double radius, const Eigen::Vector3d& gaze,
                 const Eigen::Vector3d& up, const EyeballOptions& o) {
  const Eigen::Vector3d right = up.cross(gaze).normalized(), top = gaze.cross(right);
  std::vector<double> radial = {0.0, 1.0, o.pupil_radius_mm - 0.05, o.pupil_radius_mm + 0.05, 3.2, 4.4,
                                o.iris_radius_mm - 0.55, o.iris_radius_mm - 0.45, o.iris_radius_mm + 0.55,
                                o.iris_radius_mm + 0.65};
  std::vector<double> polar;
  for (double r : radial) polar.push_back(std::asin(std::min(1.0, r / radius)));
  for (double deg : {50.0, 70.0, 90.0, 115.0, 140.0, 165.0}) polar.push_back(std::max(polar.back() + 0.05, deg * std::numbers::pi / 180));
  constexpr int segments = 40;
  const int pole = b.add(centre + radius * gaze, eye_colour(0, 0, o));
  std::vector<std::vector<int>> rings;
  for (size_t r = 1; r < polar.size(); ++r) {
    std::vector<int> ring;
    for (int k = 0; k < segments; ++k) {
      const double az = 2 * std::numbers::pi * k / segments;
      const Eigen::Vector3d dir = std::cos(polar[r]) * gaze + std::sin(polar[r]) * (std::cos(az) * right + std::sin(az) * top);
      const double radial_mm = polar[r] < std::numbers::pi / 2 ? radius * std::sin(polar[r]) : 1e9;
      ring.push_back(b.add(centre + radius * dir, eye_colour(radial_mm, az, o)));
    }
    rings.push_back(ring);
  }
  const int back = b.add(centre - radius * gaze, eye_colour(1e9, 0, o));
  const int first = b.triangle_count();
  for (int k = 0; k < segments; ++k) b.triangle(pole, rings[0][k], rings[0][(k + 1) % segments]);
  for (size_t r = 0; r + 1 < rings.size(); ++r)
    for (int k = 0; k < segments; ++k) {
      const int k1 = (k + 1) % segments;
      b.quad(rings[r][k], rings[r + 1][k], rings[r + 1][k1], rings[r][k1]);
    }
  for (int k = 0; k < segments; ++k) b.triangle(rings.back()[(k + 1) % segments], rings.back()[k], back);
  b.orient_outward(first);
}

// The socket behind an eyeball: the back of a larger concentric sphere (polar angles 70°–180° from the
// gaze), dark, so that an oblique view past the eyeball into the opening's corners sees a socket, not the
// inside of the head. Every vertex is kept behind the face (FaceDepth) wherever the face covers it.
void add_socket(PartBuilder& b, const Eigen::Vector3d& centre, double radius, const Eigen::Vector3d& gaze,
                const Eigen::Vector3d& up, const FaceDepth& face_depth, double margin) {
  const Eigen::Vector3d right = up.cross(gaze).normalized(), top = gaze.cross(right);
  const Eigen::Vector3f rim_colour(0.42f, 0.19f, 0.16f), deep(0.10f, 0.035f, 0.03f);  // the lids' inner skin
  const double polar_deg[] = {70, 90, 115, 140, 165};
  constexpr int segments = 40;
  std::vector<std::vector<int>> rings;
  for (size_t r = 0; r < std::size(polar_deg); ++r) {
    const double polar = polar_deg[r] * std::numbers::pi / 180;
    const Eigen::Vector3f colour = rim_colour + (deep - rim_colour) * float(r) / float(std::size(polar_deg) - 1);
    std::vector<int> ring;
    for (int k = 0; k < segments; ++k) {
      const double az = 2 * std::numbers::pi * k / segments;
      const Eigen::Vector3d dir = std::cos(polar) * gaze + std::sin(polar) * (std::cos(az) * right + std::sin(az) * top);
      ring.push_back(b.add(face_depth.behind(centre + radius * dir, margin), colour));
    }
    rings.push_back(ring);
  }
  const int back = b.add(face_depth.behind(centre - radius * gaze, margin), deep);
  for (size_t r = 0; r + 1 < rings.size(); ++r)
    for (int k = 0; k < segments; ++k) {
      const int k1 = (k + 1) % segments;
      b.quad(rings[r][k], rings[r][k1], rings[r + 1][k1], rings[r + 1][k]);  // facing the centre
    }
  for (int k = 0; k < segments; ++k) b.triangle(rings.back()[k], rings.back()[(k + 1) % segments], back);
}

}  // namespace

Eyeballs build_eyeballs(const DenseModel& face, const std::vector<std::vector<int>>& loops, const FrontViewFrame& frame,
                        const EyeballOptions& o) {
  const RowMatrixX3f& mean = face.mean.positions;
  const int q = face.mode_count();
  Eyeballs r;
  PartBuilder b;
  const Eigen::Vector3d gaze = frame.axis.normalized();
  const Eigen::Vector3d up = (frame.up - frame.up.dot(gaze) * gaze).normalized();
  for (const std::vector<int>& loop : loops) {
    std::vector<Eigen::Vector3d> rim;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int v : loop) rim.push_back(mean.row(v).transpose().cast<double>()), c += rim.back();
    c /= static_cast<double>(rim.size());
    double half_width = 0;  // the opening's reach from its centre, across the view
    for (const Eigen::Vector3d& p : rim) {
      const Eigen::Vector3d d = p - c;
      half_width = std::max(half_width, (d - d.dot(gaze) * gaze).norm());
    }
    const double radius = std::max(o.min_radius_mm, half_width + o.cover_margin_mm);
    const Eigen::Vector3d centre = c - retreat(rim, c, gaze, radius + o.lid_gap_mm) * gaze;
    add_eyeball(b, centre, radius, gaze, up, o);
    ViewBox around;  // the eye and the skin around it
    const Eigen::Vector2d at = frame.project(centre);
    const double reach = 2 * (radius + o.socket_gap_mm);
    around.x_min = at.x() - reach, around.x_max = at.x() + reach, around.y_min = at.y() - reach, around.y_max = at.y() + reach;
    add_socket(b, centre, radius + o.socket_gap_mm, gaze, up, FaceDepth(face, frame, around, 3.0), o.socket_margin_mm);
    r.centres.push_back(centre);
    r.radii.push_back(radius);
  }
  r.part = b.finish("eyes");
  r.part.position_modes = Eigen::MatrixXf::Zero(3 * r.part.vertex_count(), q);
  r.part.normal_modes = Eigen::MatrixXf::Zero(3 * r.part.vertex_count(), q);
  char line[160];
  std::snprintf(line, sizeof line, "eyes: %zu eyeballs (radius %.1f mm) behind the eye openings", r.radii.size(),
                r.radii.empty() ? 0.0 : r.radii[0]);
  r.message = line;
  return r;
}

}  // namespace dh
