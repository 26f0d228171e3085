// Distance along a mesh's surface: Dijkstra over its edges (edge length = the straight distance between
// its ends), from a set of source vertices, up to a width. What the lip band (dense/normal_transfer.cpp) and
// the tests' bands around the mouth rim measure.
#pragma once

#include <vector>

#include "common/mesh.h"

namespace dh {

// Per vertex of `positions` (V × 3, mm): the surface distance to the nearest vertex of `sources` (0 there),
// +inf beyond `width` mm (or unreachable).
std::vector<double> surface_distance(const RowMatrixX3f& positions, const RowMatrixX3i& triangles,
                                     const std::vector<int>& sources, double width);

}  // namespace dh
