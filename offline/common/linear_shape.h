// x = mean + modes · α: the evaluation of a linear shape model, in one place. The sparse model (paper eq. 2,
// and eq. 4 for a scan's fit) and the dense one (eq. 3) are both this; the GPU blend
// (shaders/blend.comp.glsl) is the same sum for the player. Layout: x0 y0 z0 x1 … (3V), modes 3V × q, α q.
//
// The forms below are the ones their callers used before they shared them, each kept to the last bit
// (Eigen rounds `mean + modes·α` and `(modes·α) + mean` differently).
#pragma once

#include <Eigen/Core>

namespace dh {

// 3V: mean + modes·α.
Eigen::VectorXd linear_shape(const Eigen::VectorXd& mean, const Eigen::MatrixXd& modes,
                             const Eigen::VectorXd& alpha);

// V × 3 rows, for a mean stored as rows (the densification's): row v = mean_v + (modes·α)_v.
Eigen::MatrixX3d linear_shape(const Eigen::MatrixX3d& mean, const Eigen::MatrixXd& modes,
                              const Eigen::VectorXd& alpha);

// Point i alone (rows 3i…3i+2 of the product), for fits that move one marker at a time. q may be 0.
Eigen::Vector3d linear_shape_point(const Eigen::VectorXd& mean, const Eigen::MatrixXd& modes,
                                   const Eigen::VectorXd& alpha, int i);

// Vertex i alone of the rows form, for smoothing that changes a few vertices' modes at a time.
Eigen::Vector3d linear_shape_point(const Eigen::MatrixX3d& mean, const Eigen::MatrixXd& modes,
                                   const Eigen::VectorXd& alpha, int i);

}  // namespace dh
