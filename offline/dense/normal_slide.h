// The slide of a matched point along the scan towards where the scan faces the way it should (issue 13).
//
// A transfer line meets the scan at a point whose place along the skin comes from the markers around it,
// which misplace it where the skin moves at a finer scale than they are spaced. Where the scan curves (the
// nose, the lips, the folds beside them), its normal says where along the skin the point lies, and the
// transfer predicts that normal too: the reference vertex's, turned as the sparse mesh turns. So the point
// moves along the scan's tangent plane by t, the minimiser of
//
//   E(t) = |n(x + t) − n_e|² / σ_a²  +  |x + t − x₀|² / σ_d²,
//
// x₀ the matched point, n_e the expected normal, n the scan's smooth normal field, σ_a (radians) how far a
// normal may be trusted and σ_d (mm) how far the point may move for it. Gauss–Newton on n(x + t) ≈ n(x) +
// J t, J the gradient of the normal field on the triangle under x (the smooth vertex normals blended
// linearly there); each step but the last is followed by a new crossing of the scan along n(x) and the
// tangent plane there.
// On flat skin J ≈ 0 and the point stays; one step moves it at most about σ_d·|n − n_e| / (2σ_a).
#pragma once

#include <Eigen/Core>

#include "common/mesh.h"

namespace dh {

class RayCaster;

struct NormalSlideOptions {
  // σ_a and σ_d above; angle 0 = no slide. Only their ratio sets the minimiser.
  // Measured in the transfer (moving region, correspondence RMS; sample / unseen-lips variant / face × 1.2 /
  // × 0.8): no slide 0.850 / 0.932 / 1.087 / 0.706 mm; 6° 0.862 / 0.926 / 1.060 / 0.718; 9° 0.848 / 0.919 /
  // 1.060 / 0.701; 12° 0.843 / 0.919 / 1.063 / 0.696; 18° 0.844 / 0.923 / 1.069 / 0.696; 12° in four steps
  // 0.844 / 0.919 / 1.062 / 0.696. The whole-sequence lip error (the mean per-frame largest) 2.001 → 2.015
  // mm at 12°. With the densification's residual test off (densify.h): none 0.843 / 0.927 / 1.073 / 0.698;
  // 10° 0.837 / 0.913 / 1.049 / 0.692; 12° 0.837 / 0.913 / 1.051 / 0.690; 15° 0.836 / 0.915 / 1.053 /
  // 0.689; 12° in one step 0.834 / 0.913 / 1.062 / 0.686. (All with every step crossing the scan again;
  // with the last one left on its tangent plane, as now: 0.842 / 0.914 / 1.053 / 0.695 mm, lip error 1.994.)
  // A soft arg-min over the scan's vertices within 3 mm instead of the gradient went the wrong way
  // (0.895-0.964 on the sample): the vertices' density pulls the point towards where they crowd.
  double angle_deg = 12.0;
  double distance_mm = 1.5;
  int steps = 2;
};

// The scan as the slide sees it: its ray caster, mesh, the smooth vertex normals compared with the expected
// normal (and differentiated), and the normals of the tangent planes the points are put on (null: the
// crossing itself).
struct SlideSurface {
  const RayCaster* caster = nullptr;
  const RowMatrixX3f* positions = nullptr;
  const RowMatrixX3i* triangles = nullptr;
  const RowMatrixX3f* smooth_normals = nullptr;
  const RowMatrixX3f* plane_normals = nullptr;
};

// A matched point on the scan: the point (on the tangent plane at the crossing), the crossing and its
// triangle. After a slide with tangent planes, the point lies on the plane of its last crossing, moved
// along it by the last step.
struct ScanPoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero(), hit = Eigen::Vector3d::Zero();
  int triangle = -1;
};

// `start` slid towards where the scan's normal is `expected_normal` (unit), E(t) above; `start` itself with
// the slide off, a zero expected normal or no triangle. A step whose crossing the caster cannot find (off
// the scan's edge) ends the slide where the last step left it.
ScanPoint slide_towards_normal(const ScanPoint& start, const Eigen::Vector3d& expected_normal,
                               const SlideSurface& scan, const NormalSlideOptions& options);

}  // namespace dh
