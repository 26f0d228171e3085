// The mouth cavity and the teeth (see mouth_interior.h).
#include "dense/mouth_interior.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "common/dense_decompositions.h"
#include "common/error.h"
#include "common/mesh_normals.h"
#include "common/surface_distance.h"
#include "dense/face_depth.h"
#include "dense/part_builder.h"

namespace dh {
namespace {

struct MouthFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Matrix3d basis = Eigen::Matrix3d::Identity();  // columns: x (viewer's right), y (up), z (to the viewer)
  Eigen::Vector3d local(const Eigen::Vector3d& p) const { return basis.transpose() * (p - origin); }
  Eigen::Vector3d world(const Eigen::Vector3d& l) const { return origin + basis * l; }
};

MouthFrame mouth_frame(const RowMatrixX3f& mean, const std::vector<int>& loop, const FrontViewFrame& view) {
  MouthFrame f;
  for (int v : loop) f.origin += mean.row(v).transpose().cast<double>();
  f.origin /= static_cast<double>(loop.size());
  const Eigen::Vector3d z = view.axis.normalized();
  const Eigen::Vector3d y = (view.up - view.up.dot(z) * z).normalized();
  f.basis.col(0) = y.cross(z), f.basis.col(1) = y, f.basis.col(2) = z;
  return f;
}

// The rim in the mouth frame: its width and the heights of the upper and lower lips' edges at the middle
// (rim vertices within 15 % of the width of x = 0, above / below the centroid).
struct RimShape {
  double width = 0, x_min = 0, x_max = 0, upper_y = 0, lower_y = 0;
  int upper_middle = -1, lower_middle = -1;  // the face vertices at upper_y and lower_y
};

RimShape rim_shape(const RowMatrixX3f& mean, const std::vector<int>& loop, const MouthFrame& f) {
  RimShape r;
  r.x_min = std::numeric_limits<double>::infinity(), r.x_max = -r.x_min;
  std::vector<Eigen::Vector3d> local;
  for (int v : loop) {
    local.push_back(f.local(mean.row(v).transpose().cast<double>()));
    r.x_min = std::min(r.x_min, local.back().x()), r.x_max = std::max(r.x_max, local.back().x());
  }
  r.width = r.x_max - r.x_min;
  double upper = -std::numeric_limits<double>::infinity(), lower = -upper;
  for (const Eigen::Vector3d& l : local) {
    if (std::abs(l.x()) > 0.15 * r.width) continue;
    if (l.y() >= 0) upper = std::max(upper, l.y()); else lower = std::min(lower, l.y());
  }
  r.upper_y = std::isfinite(upper) ? upper : 0.0;
  r.lower_y = std::isfinite(lower) ? lower : 0.0;
  // The innermost edges count: the lowest point of the upper lip's edge near the middle, and the highest of
  // the lower's (a smile's raised middle would otherwise hide the teeth).
  for (size_t i = 0; i < local.size(); ++i) {
    const Eigen::Vector3d& l = local[i];
    if (std::abs(l.x()) > 0.15 * r.width) continue;
    if (l.y() >= 0) {
      if (l.y() <= r.upper_y) r.upper_y = l.y(), r.upper_middle = loop[i];
    } else if (l.y() >= r.lower_y) {
      r.lower_y = l.y();
      r.lower_middle = loop[i];
    }
  }
  return r;
}

// The dental arch z = z0 − κ x² (mouth frame) and arc length along it from x = 0.
struct Arch {
  double z0 = 0, kappa = 0;
  double z(double x) const { return z0 - kappa * x * x; }
  Eigen::Vector2d outward(double x) const { return Eigen::Vector2d(2 * kappa * x, 1.0).normalized(); }  // (x, z)
  double x_at_arc(double s) const {  // |x| whose arc length from 0 is |s|, sign of s
    const double target = std::abs(s);
    double x = 0, len = 0;
    const double step = 0.02;
    while (len < target) {
      const double dz = 2 * kappa * (x + 0.5 * step);
      len += step * std::sqrt(1 + dz * dz);
      x += step;
    }
    return s < 0 ? -x : x;
  }
};

struct ToothRow {
  bool upper = true;
  Arch arch;
  double y_tip = 0, height = 0;       // the edge and the height towards the root (up for upper teeth)
  double tip_thickness = 0, root_thickness = 0, bulge = 0, gap = 0;
  std::vector<double> widths;         // from the middle outwards, one side (mm along the arch)
};

const Eigen::Vector3f kEnamel(0.82f, 0.76f, 0.62f), kEdge(0.62f, 0.64f, 0.66f), kGum(0.50f, 0.16f, 0.16f);

// One tooth: a closed slab over arc [s0, s1], its edge rounded at the corners.
void add_tooth(PartBuilder& b, const ToothRow& row, const MouthFrame& f, double s0, double s1) {
  constexpr int nu = 5, nh = 5;
  const double half = 0.5 * (s1 - s0);
  auto point = [&](int i, int j, bool front) {
    const double h = static_cast<double>(j) / nh;
    const double corner = 0.35 * half * std::pow(std::max(0.0, 1.0 - h / 0.3), 2);
    const double m = row.gap + corner;
    const double s = s0 + m + (s1 - s0 - 2 * m) * i / nu;
    const double x = row.arch.x_at_arc(s);
    const Eigen::Vector2d n = row.arch.outward(x);
    const double y = row.y_tip + (row.upper ? 1 : -1) * row.height * h;
    const double across = 2.0 * i / nu - 1.0;
    const double offset = front ? row.bulge * (1 - across * across)
                                : -(row.tip_thickness + (row.root_thickness - row.tip_thickness) * std::pow(h, 0.7));
    const Eigen::Vector3d local(x + offset * n.x(), y, row.arch.z(x) + offset * n.y());
    const Eigen::Vector3f colour = h > 0.85 ? kGum : (h < 0.12 ? Eigen::Vector3f(kEdge + (kEnamel - kEdge) * float(h / 0.12)) : kEnamel);
    return b.add(f.world(local), colour);
  };
  int F[nu + 1][nh + 1], B[nu + 1][nh + 1];
  for (int i = 0; i <= nu; ++i)
    for (int j = 0; j <= nh; ++j) F[i][j] = point(i, j, true), B[i][j] = point(i, j, false);
  const int first = b.triangle_count();
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nh; ++j) {
      b.quad(F[i][j], F[i + 1][j], F[i + 1][j + 1], F[i][j + 1]);
      b.quad(B[i][j + 1], B[i + 1][j + 1], B[i + 1][j], B[i][j]);
    }
  for (int i = 0; i < nu; ++i) {
    b.quad(B[i][0], B[i + 1][0], F[i + 1][0], F[i][0]);
    b.quad(F[i][nh], F[i + 1][nh], B[i + 1][nh], B[i][nh]);
  }
  for (int j = 0; j < nh; ++j) {
    b.quad(F[0][j], F[0][j + 1], B[0][j + 1], B[0][j]);
    b.quad(B[nu][j], B[nu][j + 1], F[nu][j + 1], F[nu][j]);
  }
  b.orient_outward(first);  // whichever way the row runs (upper or lower), the normals point out of the tooth
}

void add_tooth_row(PartBuilder& b, const ToothRow& row, const MouthFrame& f) {
  for (int side : {-1, 1}) {
    double s = 0;
    for (double w : row.widths) {
      const double a = side * s, c = side * (s + w);
      add_tooth(b, row, f, std::min(a, c), std::max(a, c));
      s += w;
    }
  }
}

// Mode 1's coefficient that opens the mouth by `sigmas` σ: the sign that drops the jaw at `vertex`.
double opening_alpha(const DenseModel& face, int vertex, const MouthFrame& f, const JawMotion& jaw, double sigmas) {
  const Eigen::Vector3d p = face.mean.positions.row(vertex).transpose().cast<double>();
  return (f.basis.col(1).dot(jaw.point_modes(p).col(0)) > 0 ? -1.0 : 1.0) * sigmas * face.sigma[0];
}

// The height of a lip's edge (face vertex `vertex`) in the mouth frame at α = alpha1 on mode 1, relative
// to the head (jaw = nullptr: where the upper teeth are) or to the jaw (the lower teeth).
double lip_edge_height(const DenseModel& face, int vertex, const MouthFrame& f, const JawMotion* jaw, double alpha1) {
  const Eigen::Vector3d p = face.mean.positions.row(vertex).transpose().cast<double>();
  Eigen::Vector3d motion = face.position_modes.block<3, 1>(3 * static_cast<Eigen::Index>(vertex), 0).cast<double>();
  if (jaw) motion -= jaw->point_modes(p).col(0);
  return f.local(p).y() + alpha1 * f.basis.col(1).dot(motion);
}

// The lip vertices: the face within `band` mm of the rim (surface distance).
std::vector<int> lip_vertices(const DenseModel& face, const std::vector<int>& loop, double band) {
  const std::vector<double> d = surface_distance(face.mean.positions, face.mean.triangles, loop, band);
  std::vector<int> lips;
  for (size_t v = 0; v < d.size(); ++v)
    if (std::isfinite(d[v])) lips.push_back(static_cast<int>(v));
  return lips;
}

// The smallest depth of a lip vertex in front of the arch surface z = −κx², g = z + κx², over the
// ellipsoid ‖β‖ ≤ r (β = α/σ) where the vertex is level with the row (y in [y_lo, y_hi]); +inf when it
// never is. `l`: the vertex at the mean (mouth frame), `d`: its motion per unit β (3 × q). Only the 3-D
// image γ = Vᵀβ of the SVD d = U S Vᵀ moves the vertex (‖γ‖ ≤ r), and g is convex in γ with linear
// constraints: a grid over the 3-D ball, refined around its best point, is exact to a few microns
// (the build's whole check: ~0.1 s for the sample's 1150 lip vertices).
double lowest_level_depth(const Eigen::Vector3d& l, const Eigen::Matrix<double, 3, Eigen::Dynamic>& d, double kappa,
                          double r, double y_lo, double y_hi) {
  // U S from the eigen-decomposition of d dᵀ = U S² Uᵀ (3 × 3): the ball's image under d is the same.
  const SymmetricEigen e = symmetric_eigen(Eigen::MatrixXd(d * d.transpose()));
  const Eigen::Matrix3d US = e.vectors * e.values.cwiseMax(0.0).cwiseSqrt().asDiagonal();
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  // A 17³ grid over the ball, then four 9³ grids around the best point, each a third of the last's step.
  int half = 8;
  double step = r / 8;
  for (int round = 0; round < 5; ++round, half = 4, step /= 3) {
    Eigen::Vector3d best_at = centre;
    for (int i = -half; i <= half; ++i)
      for (int j = -half; j <= half; ++j)
        for (int k = -half; k <= half; ++k) {
          const Eigen::Vector3d g = centre + step * Eigen::Vector3d(i, j, k);
          if (g.squaredNorm() > r * r) continue;
          const Eigen::Vector3d p = l + US * g;
          if (p.y() < y_lo || p.y() > y_hi) continue;
          const double depth = p.z() + kappa * p.x() * p.x();
          if (depth < best) best = depth, best_at = g;
        }
    if (!std::isfinite(best)) return best;
    centre = best_at;
  }
  return best;
}

// The arch's front z0 that keeps every lip vertex `clearance` in front of it (z ≥ z0 − κx² + clearance)
// for every α in the σ ellipsoid of radius `radius` at which the vertex is level with the row (within 1 mm
// of its height range; lowest_level_depth); the lip's motion is taken relative to the teeth (the head for
// the upper row, the jaw for the lower).
double arch_front(const DenseModel& face, const std::vector<int>& lips, const MouthFrame& f, const ToothRow& row,
                  const JawMotion* jaw, double x_end, double radius, double clearance, double z_guess) {
  const double y_lo = row.upper ? row.y_tip : row.y_tip - row.height;
  const double y_hi = row.upper ? row.y_tip + row.height : row.y_tip;
  double z0 = std::numeric_limits<double>::infinity();
  for (int v : lips) {
    const Eigen::Vector3d p = face.mean.positions.row(v).transpose().cast<double>();
    Eigen::Matrix<double, 3, Eigen::Dynamic> d = face.position_modes.middleRows(3 * static_cast<Eigen::Index>(v), 3).cast<double>();
    const Eigen::Vector3d l = f.local(p);
    // Relative to the tooth in front of which the vertex is (on the arch at its height and across, at
    // the guessed depth): the jaw's rotation moves that point, not the lip's own, with the teeth.
    if (jaw) d -= jaw->point_modes(f.world(Eigen::Vector3d(l.x(), l.y(), z_guess - row.arch.kappa * l.x() * l.x())));
    d = (f.basis.transpose() * d) * face.sigma.asDiagonal();  // per unit β, mouth frame
    if (std::abs(l.x()) - radius * d.row(0).norm() > x_end + 1) continue;  // never beside the row
    const double lowest = lowest_level_depth(l, d, row.arch.kappa, radius, y_lo - 1, y_hi + 1);
    z0 = std::min(z0, lowest - clearance);
  }
  return z0;
}

// The cavity: rings from the rim (ring 0, the rim itself) back into the head, through an ellipse that holds
// the teeth, closed at the back. Ring 0 copies the rim's mean and modes; deeper rings move like the head
// above the mouth's middle and like the jaw below it, blended in from the rim over the first ring.
ModelPart build_cavity(const DenseModel& face, const std::vector<int>& loop, const MouthFrame& f, const JawMotion& jaw,
                       const FaceDepth& face_depth, double half_x, double half_y, double depth, int rings, double margin) {
  PartBuilder b;
  const int n = static_cast<int>(loop.size()), q = face.mode_count();
  const Eigen::Vector3f mouth_wall(0.30f, 0.075f, 0.07f), throat(0.035f, 0.01f, 0.01f);
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> modes;
  std::vector<std::vector<int>> ring(rings + 1);
  // Depth and size of each ring (fractions of `depth` and of the ellipse); ring 1 is halfway from the rim.
  auto ring_depth = [&](int j) { return j == 1 ? 0.07 : 0.12 + 0.83 * (j - 2) / std::max(1, rings - 2); };
  auto ring_scale = [&](int j) { const double t = (j - 2.0) / std::max(1, rings - 2); return j <= 2 ? 1.0 : std::cos(1.35 * t * t); };
  for (int j = 0; j <= rings; ++j) {
    const Eigen::Vector3f colour = mouth_wall + (throat - mouth_wall) * std::min(1.0f, float(j) / float(rings - 1));
    for (int i = 0; i < n; ++i) {
      const int v = loop[i];
      const Eigen::Vector3d rim = face.mean.positions.row(v).transpose().cast<double>();
      const Eigen::Matrix<double, 3, Eigen::Dynamic> rim_modes =
          face.position_modes.middleRows(3 * static_cast<Eigen::Index>(v), 3).cast<double>();
      if (j == 0) {
        ring[j].push_back(b.add(rim, colour));
        modes.push_back(rim_modes);
        continue;
      }
      const Eigen::Vector3d l = f.local(rim);
      const double angle = std::atan2(l.y() / half_y, l.x() / half_x);
      const double s = ring_scale(j);
      Eigen::Vector3d e(s * half_x * std::cos(angle), s * half_y * std::sin(angle), -depth * ring_depth(j));
      const double t = j == 1 ? 0.5 : 1.0;
      if (j == 1) e.z() = l.z() - depth * ring_depth(1);
      const Eigen::Vector3d p = face_depth.behind(f.world((1 - t) * l + t * e), margin);
      const double below = std::clamp((2.0 - f.local(p).y()) / 8.0, 0.0, 1.0);
      const double jaw_share = below * below * (3 - 2 * below);
      ring[j].push_back(b.add(p, colour));
      modes.push_back((1 - t) * rim_modes + t * jaw_share * jaw.point_modes(p));
    }
  }
  const int apex = b.add(f.world(Eigen::Vector3d(0, 0, -depth)), throat);
  modes.push_back(jaw.point_modes(f.world(Eigen::Vector3d(0, 0, -depth))) * 0.5);
  // The rim's edges run (a → b) in the face's triangles; the cavity's first strip runs them the other way,
  // so the cavity continues the face's orientation (front = towards the mouth's inside).
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < n; ++i) {
      const int i1 = (i + 1) % n;
      b.quad(ring[j][i1], ring[j][i], ring[j + 1][i], ring[j + 1][i1]);
    }
  for (int i = 0; i < n; ++i) b.triangle(ring[rings][(i + 1) % n], ring[rings][i], apex);
  ModelPart part = b.finish("mouth_cavity");
  part.position_modes.resize(3 * part.vertex_count(), q);
  for (int v = 0; v < part.vertex_count(); ++v) part.position_modes.middleRows(3 * v, 3) = modes[v].cast<float>();
  return part;
}

ModelPart rigid_part(PartBuilder& b, const std::string& name, const JawMotion* jaw, int q) {
  ModelPart part = b.finish(name);
  part.position_modes = Eigen::MatrixXf::Zero(3 * part.vertex_count(), q);
  if (jaw)
    for (int v = 0; v < part.vertex_count(); ++v)
      part.position_modes.middleRows(3 * v, 3) =
          jaw->point_modes(part.mesh.positions.row(v).transpose().cast<double>()).cast<float>();
  return part;
}

}  // namespace

// ~90 lines: the interior's dimensions are worked out in one place, from the opening, so that every size
// below reads against the others (arch, rows, clearance, cavity).
MouthInterior build_mouth_interior(const DenseModel& face, const std::vector<int>& loop, const JawMotion& jaw,
                                   const FrontViewFrame& view, const MouthInteriorOptions& opt) {
  if (loop.size() < 3) throw Error("mouth interior: the mouth rim has " + std::to_string(loop.size()) + " vertices");
  const int q = face.mode_count();
  MouthInterior r;
  const MouthFrame f = mouth_frame(face.mean.positions, loop, view);
  const RimShape rim = rim_shape(face.mean.positions, loop, f);
  r.opening_width_mm = rim.width;
  r.scale = rim.width / 50.0;
  const double s = r.scale;

  ToothRow upper, lower;
  upper.upper = true;
  upper.arch.kappa = opt.arch_depth_mm / (opt.arch_half_width_mm * opt.arch_half_width_mm * s);
  // The upper edge: under the upper lip at the mean, and still showing under it with the mouth wide open
  // (mode 1 at 2σ: the upper lip stretches down over the teeth as the jaw drops).
  const double open = rim.lower_middle >= 0 ? opening_alpha(face, rim.lower_middle, f, jaw, 2.0) : 0.0;
  upper.y_tip = rim.upper_y - 2.0 * s;
  if (rim.upper_middle >= 0)
    upper.y_tip = std::min(upper.y_tip, lip_edge_height(face, rim.upper_middle, f, nullptr, open) - 1.5 * s);
  upper.height = opt.upper_height_mm * s;
  upper.tip_thickness = 1.4 * s, upper.root_thickness = 6.5 * s, upper.bulge = 0.6 * s, upper.gap = 0.12 * s;
  upper.widths = {8.5 * s, 6.6 * s, 7.6 * s, 7.0 * s, 6.6 * s};
  lower = upper;
  lower.upper = false;
  lower.arch.kappa = upper.arch.kappa * 1.1;
  // The lower edge: above the lower lip at the mean, and showing over it when the mouth is wide open, but
  // no higher than a third of the way up the upper incisors (it closes behind them).
  lower.y_tip = std::max(rim.lower_y + 1.5 * s, upper.y_tip - 2.5 * s);
  if (rim.lower_middle >= 0)
    lower.y_tip = std::max(lower.y_tip, lip_edge_height(face, rim.lower_middle, f, &jaw, open) + 1.0 * s);
  lower.y_tip = std::min(lower.y_tip, upper.y_tip + upper.height / 3);
  lower.height = opt.lower_height_mm * s;
  lower.tip_thickness = 1.2 * s, lower.root_thickness = 5.5 * s;
  lower.widths = {5.4 * s, 5.9 * s, 6.9 * s, 7.0 * s, 7.1 * s};
  auto row_end = [](const ToothRow& row) {
    double total = 0;
    for (double w : row.widths) total += w;
    return std::abs(row.arch.x_at_arc(total));
  };

  const std::vector<int> lips = lip_vertices(face, loop, opt.lip_band_mm);
  r.lip_vertices = static_cast<int>(lips.size());
  upper.arch.z0 = arch_front(face, lips, f, upper, nullptr, row_end(upper), opt.sigma_radius, opt.clearance_mm, 0.0);
  if (!std::isfinite(upper.arch.z0)) upper.arch.z0 = -3 * s;  // no lip in front of the row: just behind the rim
  // The lower incisors close behind the upper ones (an overjet of the upper edge's thickness).
  // The lower row's constraint depends (through the jaw's rotation) on where the row is: twice, from a guess.
  lower.arch.z0 = -5 * s;
  for (int pass = 0; pass < 2; ++pass)
    lower.arch.z0 = std::min(arch_front(face, lips, f, lower, &jaw, row_end(lower), opt.sigma_radius, opt.clearance_mm,
                                        lower.arch.z0),
                             upper.arch.z0 - upper.tip_thickness - 1.6 * s);
  r.upper_front_mm = upper.arch.z0, r.lower_front_mm = lower.arch.z0;

  PartBuilder ub, lb;
  add_tooth_row(ub, upper, f);
  add_tooth_row(lb, lower, f);
  r.upper_teeth = rigid_part(ub, "upper_teeth", nullptr, q);
  r.lower_teeth = rigid_part(lb, "lower_teeth", &jaw, q);

  const double half_x = std::max(row_end(upper), 0.5 * rim.width) + 6 * s;
  const double half_y = std::max(upper.y_tip + upper.height, lower.height - lower.y_tip) + 5 * s;
  ViewBox around;  // the mouth and what the cavity can reach behind the cheeks
  const Eigen::Vector2d centre = view.project(f.origin);
  around.x_min = centre.x() - 2 * half_x, around.x_max = centre.x() + 2 * half_x;
  around.y_min = centre.y() - 3 * half_y, around.y_max = centre.y() + 3 * half_y;
  const FaceDepth face_depth(face, view, around, opt.sigma_radius);
  r.cavity = build_cavity(face, loop, f, jaw, face_depth, half_x, half_y, opt.cavity_depth_mm * s, opt.cavity_rings,
                          opt.cavity_margin_mm * s);
  for (ModelPart* p : {&r.cavity, &r.upper_teeth, &r.lower_teeth})
    p->normal_modes = secant_normal_modes(p->mesh.positions, p->mesh.triangles, p->position_modes, face.sigma, 1);

  char line[240];
  std::snprintf(line, sizeof line,
                "mouth interior: opening %.1f mm wide; teeth %.1f / %.1f mm behind the rim's centre and their edges "
                "%.1f / %.1f mm above it (upper / lower), clear of %d lip vertices by %.1f mm for every α within %.0fσ",
                rim.width, -upper.arch.z0, -lower.arch.z0, upper.y_tip, lower.y_tip, r.lip_vertices, opt.clearance_mm,
                opt.sigma_radius);
  r.message = line;
  return r;
}

}  // namespace dh
