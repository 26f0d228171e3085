// A mesh's edge graph: per vertex the vertices it shares an edge with.
#pragma once

#include <vector>

#include "common/mesh.h"

namespace dh {

// Per vertex 0..vertex_count−1 its neighbours along the triangles' edges, sorted, each once (an interior edge
// lies in two triangles). The triangles' indices must be below vertex_count.
std::vector<std::vector<int>> vertex_neighbours(const RowMatrixX3i& triangles, Eigen::Index vertex_count);

}  // namespace dh
