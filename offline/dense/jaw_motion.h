// The jaw as a rigid body driven by the face's coefficients (issue 14). The chin's displacement under each
// dense mode k is fitted by the best linearised rigid motion, a twist ξ_k = (ω_k, t_k) about a pivot c:
//   u(p) = ω_k × (p − c) + t_k   ≈ Δ_k at the chin's vertices   (least squares, 6 unknowns per mode)
// so any α gives a jaw pose ω = Σ α_k ω_k, t = Σ α_k t_k, and a point p fixed to the jaw moves by
// J(p) Ξ α with J(p) = [−[p − c]×  I] (3 × 6), Ξ = [ξ_1 … ξ_q]. It is linear in α like the face (eq. 3), so
// the lower teeth and the cavity's floor blend with the face in one pass. Linear in the rotation too: at the
// jaw's ±3σ (a few degrees) the shear that leaves in a tooth is under 1 % of its size.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/front_view.h"
#include "common/mesh.h"

namespace dh {

struct JawRegionOptions {
  double below_mouth_mm = 8;   // the chin starts this far below the mouth opening's lowest point (view y)
  double chin_height_mm = 35;  // … and extends this far down
  double half_width = 0.5;     // |x − mouth centre| ≤ this × the opening's width
  double behind_mm = 20;       // front of the face only: at most this far behind the opening (view z)
};

struct JawMotion {
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();  // c: the chin region's centroid (mean shape, mm)
  Eigen::MatrixXd twist;          // 6 × q: rows 0–2 ω_k (rad per unit α), rows 3–5 t_k (mm per unit α)
  std::vector<int> chin_vertices;  // the face vertices fitted
  Eigen::VectorXd rigid_share;     // q: share of the chin's displacement energy the rigid motion explains
  std::string message;             // what the fit saw, for the build log

  int mode_count() const { return static_cast<int>(twist.cols()); }
  // 3 × q: the displacement per unit α of a point p fixed to the jaw (mean shape coordinates).
  Eigen::Matrix<double, 3, Eigen::Dynamic> point_modes(const Eigen::Vector3d& p) const;
};

// The chin region of a face: vertices below its mouth opening (`mouth_loop`, face vertex indices), in the
// front view's frame.
std::vector<int> chin_region(const RowMatrixX3f& mean, const std::vector<int>& mouth_loop, const FrontViewFrame& frame,
                             const JawRegionOptions& options = {});

// The twists of the chin region's vertices under `modes` (3V × q, mm per unit α). Throws dh::Error when the
// region has fewer than 6 vertices (no rigid motion is determined).
JawMotion fit_jaw_motion(const RowMatrixX3f& mean, const Eigen::MatrixXf& modes, const std::vector<int>& chin);

}  // namespace dh
