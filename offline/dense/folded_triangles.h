// Triangles of a linear shape model that turn over at given coefficients: the triangle's normal on the shape
// mean + modes·α (linear_shape.h) makes more than 90° with its normal on the mean. A viewer sees a fold as a
// crumple of the skin or a dark speck (the back of a triangle; the sample's lip corners at /f/ and /S/);
// the small, noisy triangles of a scan also fold under motions that move their corners apart by a fraction
// of a millimetre.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/mesh.h"

namespace dh {

// mean: V × 3 (mm), triangles: F × 3, modes: 3V × q (x0 y0 z0 x1 …), alpha: q. Triangles of zero area on the
// mean are not counted.
int folded_triangle_count(const RowMatrixX3f& mean, const RowMatrixX3i& triangles, const Eigen::MatrixXf& modes,
                          const Eigen::VectorXd& alpha);

// The same test in double precision, as a mask over the triangles (F: 1 = folded).
std::vector<std::uint8_t> folded_triangle_mask(const Eigen::MatrixX3d& mean, const RowMatrixX3i& triangles,
                                               const Eigen::MatrixXd& modes, const Eigen::VectorXd& alpha);

}  // namespace dh
