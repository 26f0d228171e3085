// Values known at some vertices of a mesh, extended over the others by the (screened) Laplace equation on
// its edge graph: at every unknown vertex v,
//   Σ_u w_vu (x_v − x_u) + λ x_v = 0      (u over v's neighbours)
// the known vertices held at their values. λ = 0 is the plain harmonic fill (each unknown the weighted
// mean of its neighbours): smooth, no new extrema, but it carries the border's values everywhere. λ > 0
// makes the values decay away from the known vertices: with w_vu = 1/|e|² (positions given), a regular
// triangle mesh has Σ_u w_vu (x_u − x_v) = (3/2) ∇²x, so λ = 3 / (2 ℓ²) gives a decay length of ℓ mm
// (x ~ e^(−s/ℓ) at surface distance s); a vertex connected to no known one gets 0. Either way the weights
// are positive, so the extension obeys the maximum principle: |x_v| ≤ h_v · max |x| over the known
// vertices, column by column, where h is the extension of the constant 1 (1 where λ = 0).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/mesh.h"

namespace dh {

struct HarmonicExtensionOptions {
  // ℓ, mm: 0 = the plain harmonic fill (λ = 0). Needs positions (the edge lengths).
  double decay_length_mm = 0;
};

// values: V × c, read at the vertices where `known` is set, every row written on return (the known ones
// unchanged). positions: V × 3, mm, for the weights 1/|e|²; nullptr = every edge weight 1 (a mesh whose
// new vertices have no place yet: then only the plain fill). Throws dh::Error when the sizes disagree, a
// triangle names no vertex, or the plain fill meets a part of the mesh with no known vertex (singular).
void extend_harmonically(const RowMatrixX3i& triangles, const std::vector<std::uint8_t>& known,
                         const RowMatrixX3f* positions, const HarmonicExtensionOptions& options,
                         Eigen::MatrixXd* values);

}  // namespace dh
