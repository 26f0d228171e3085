// The slide of a matched point towards where the scan faces the expected way (see normal_slide.h).
#include "dense/normal_slide.h"

#include <Eigen/Dense>
#include <cmath>

#include "dense/normal_transfer.h"
#include "dense/ray_caster.h"

namespace dh {
namespace {

// How far either way a step's new crossing is looked for along the normal (mm): a step moves the point
// about a millimetre at most (normal_slide.h), so the scan lies well within this of it. The last step is
// not crossed again where the points lie on tangent planes: it stays on the plane of the step before, off
// the skin by t²κ/2 (0.004 mm for the sample's typical 0.2 mm on a 5 mm radius), and the crossings are
// most of the slide's cost.
constexpr float kRecrossReachMm = 3.0f;
// A step shorter than this (mm) ends the slide where it is: on flat skin, most of a face, the normal's
// gradient is nearly zero, and the new crossing would cost more than the few micrometres it moves.
constexpr double kStillMm = 0.005;

// The gradient of the smooth normal field on triangle f (3 × 3, mm⁻¹): the vertex normals blended linearly
// over the triangle, differentiated within its plane (zero across it). Zero for a degenerate triangle.
Eigen::Matrix3d normal_gradient(int f, const SlideSurface& scan) {
  const auto& T = *scan.triangles;
  const Eigen::Vector3d x0 = scan.positions->row(T(f, 0)).cast<double>().transpose();
  const Eigen::Vector3d n0 = scan.smooth_normals->row(T(f, 0)).cast<double>().transpose();
  Eigen::Matrix<double, 3, 2> edges, turns;
  for (int k = 1; k < 3; ++k) {
    edges.col(k - 1) = scan.positions->row(T(f, k)).cast<double>().transpose() - x0;
    turns.col(k - 1) = scan.smooth_normals->row(T(f, k)).cast<double>().transpose() - n0;
  }
  const Eigen::Matrix2d gram = edges.transpose() * edges;
  if (!(std::abs(gram.determinant()) > 1e-12)) return Eigen::Matrix3d::Zero();
  return turns * gram.inverse() * edges.transpose();
}

}  // namespace

ScanPoint slide_towards_normal(const ScanPoint& start, const Eigen::Vector3d& expected_normal,
                               const SlideSurface& scan, const NormalSlideOptions& options) {
  if (!(options.angle_deg > 0) || options.steps <= 0 || start.triangle < 0 ||
      expected_normal.squaredNorm() == 0)
    return start;
  const double inv_a2 = 1 / std::pow(options.angle_deg * M_PI / 180, 2);
  const double inv_d2 = 1 / (options.distance_mm * options.distance_mm);
  ScanPoint at = start;
  for (int step = 0; step < options.steps; ++step) {
    const Eigen::Vector3d n =
        normal_at_hit(at.hit, at.triangle, *scan.positions, *scan.triangles, *scan.smooth_normals);
    if (n.squaredNorm() == 0) break;
    // Gauss–Newton on E(t) in the tangent plane: (Pᵀ(JᵀJ/σ_a² + I/σ_d²)P) t = −P(Jᵀ(n − n_e)/σ_a² + (x −
    // x₀)/σ_d²), P the projection onto the plane (the normal's row n nᵀ keeps the system regular: t·n = 0).
    const Eigen::Matrix3d J = normal_gradient(at.triangle, scan);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - n * n.transpose();
    const Eigen::Matrix3d A =
        P * (J.transpose() * J * inv_a2 + Eigen::Matrix3d::Identity() * inv_d2) * P + n * n.transpose();
    const Eigen::Vector3d b =
        -P * (J.transpose() * (n - expected_normal) * inv_a2 + (at.point - start.point) * inv_d2);
    const Eigen::Vector3d step_along = P * A.ldlt().solve(b);
    if (step_along.norm() < kStillMm) break;
    const Eigen::Vector3d moved = at.point + step_along;
    if (step + 1 == options.steps && scan.plane_normals) {  // the last step stays on this tangent plane
      at.point = moved;
      break;
    }
    int triangle = -1;
    const float s =
        scan.caster->nearest_crossing(moved.cast<float>(), n.cast<float>(), kRecrossReachMm, &triangle);
    if (std::isnan(s)) break;
    at.hit = moved + static_cast<double>(s) * n;
    at.triangle = triangle;
    at.point = scan.plane_normals ? onto_tangent_plane(moved, at.hit, triangle, *scan.positions,
                                                       *scan.triangles, *scan.plane_normals)
                                  : at.hit;
  }
  return at;
}

}  // namespace dh
