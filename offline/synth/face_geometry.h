// Small geometry helpers over the face's triangle mesh, shared by the marker layout, the scan synthesis
// and the texture: areas, closest points, boundary loops, one-rings. In dh::synth, so they never clash with
// the dense stage's helpers of the same names.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/mesh.h"
#include "common/mesh_boundary.h"  // boundary_loops
#include "common/mesh_normals.h"   // triangle_normals, vertex_normals

namespace dh::synth {

Eigen::VectorXd triangle_areas(const RowMatrixX3f& vertices, const RowMatrixX3i& triangles);  // F, mm²

// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection §5.1.5); returns the
// barycentrics of that point.
Eigen::Vector3d closest_point_barycentrics(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                           const Eigen::Vector3d& b, const Eigen::Vector3d& c);

struct SurfaceLocation {
  int triangle = -1;
  Eigen::Vector3f bary = Eigen::Vector3f::Zero();
};
// Closest surface location to p over the triangles `candidates` (all when empty); brute force.
SurfaceLocation closest_location(const RowMatrixX3f& vertices, const RowMatrixX3i& triangles,
                                 const Eigen::Vector3d& p, const std::vector<int>& candidates = {});

// The mouth opening: of `loops`, the one passing nearest to the inner lip corner `left_corner` (within 5 mm;
// else `loop` is null), split at the loop vertices nearest to the two corners into its upper and lower paths
// (the upper one has the larger mean y). Each path lists indices into loop->vertices from corner to corner in
// the loop's edge order (edge p[i] -> p[i]+1 joins consecutive entries); both end on the corners.
struct MouthOpening {
  const BoundaryLoop* loop = nullptr;
  std::vector<int> upper, lower;
  bool upper_runs_left_to_right = true;  // the upper path starts at the left corner
};
MouthOpening find_mouth_opening(const RowMatrixX3f& vertices, const std::vector<BoundaryLoop>& loops,
                                const Eigen::Vector3f& left_corner, const Eigen::Vector3f& right_corner);

// vertex -> incident triangles.
std::vector<std::vector<int>> vertex_triangles(const RowMatrixX3i& triangles, int vertex_count);

}  // namespace dh::synth
