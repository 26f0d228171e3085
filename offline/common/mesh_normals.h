// Normals of a triangle mesh, the one implementation shared by the synthetic scans, the scan fit, the sparse
// mesh, the dense model and its glTF export, and the tests' reference for the GPU (which recomputes the same
// area-weighted normals in shaders/vertex_normals.comp, with (0, 0, 1) for a vertex in no triangle).
#pragma once

#include <Eigen/Core>

#include "common/mesh.h"

namespace dh {

// F × 3 unit face normals (counter-clockwise = front); a degenerate triangle gets a zero row.
RowMatrixX3f triangle_normals(const RowMatrixX3f& positions, const RowMatrixX3i& triangles);

// V × 3 area-weighted unit vertex normals: the sum over incident triangles of the unnormalised face normal
// (whose length is twice the area), normalised. Accumulated in double so that large meshes with many
// incident triangles per vertex round the same way on every platform. A vertex no triangle uses gets a zero
// row: callers that need a unit vector everywhere (glTF) choose their own fallback.
RowMatrixX3f vertex_normals(const RowMatrixX3f& positions, const RowMatrixX3i& triangles);

// The same in double throughout (the sparse mesh of the dense stage: N × 3 marker positions).
Eigen::MatrixX3d vertex_normals(const Eigen::MatrixX3d& positions, const RowMatrixX3i& triangles);

// Normal deltas of a linear shape x = mean + Σ_k α_k Δ_k (modes 3V × q, mm per unit α; sigma q), the glTF
// NORMAL morph targets: glTF blends them linearly in α_k, so each is the change of the vertex normals over
// ±1σ_k per unit α (a secant: a good fit across the range the face moves in). 3V × q; `threads` workers.
Eigen::MatrixXf secant_normal_modes(const RowMatrixX3f& mean, const RowMatrixX3i& triangles,
                                    const Eigen::MatrixXf& modes, const Eigen::VectorXd& sigma, int threads);

}  // namespace dh
