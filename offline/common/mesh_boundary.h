// Boundary loops of a triangle mesh: where a mesh ends (its border, holes, the mouth opening of a face), as
// vertex cycles. Shared by the synthetic scans (lips welded where they touch), the marker layout (inner lip
// markers along the mouth opening) and the normal transfer (the reference's mouth rim follows the scans').
#pragma once

#include <vector>

#include "common/mesh.h"

namespace dh {

// Boundary loops as vertex cycles, each in the order its boundary edges run (a -> b of a triangle whose
// twin edge b -> a is missing). For each boundary edge also the triangle it belongs to. Deterministic order.
struct BoundaryLoop {
  std::vector<int> vertices;
  std::vector<int> edge_triangles;  // triangle of edge vertices[i] -> vertices[i + 1 mod n]
};
std::vector<BoundaryLoop> boundary_loops(const RowMatrixX3i& triangles, int vertex_count);

}  // namespace dh
