// Small geometry helpers over the face's triangle mesh, shared by the marker layout, the scan synthesis
// and the texture: areas, closest points, boundary loops, one-rings. In dh::synth, so they never clash with
// the dense stage's helpers of the same names.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/mesh.h"
#include "common/mesh_normals.h"  // triangle_normals, vertex_normals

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

// Boundary loops as vertex cycles, each in the order its boundary edges run (a -> b of a triangle whose
// twin edge b -> a is missing). For each boundary edge also the triangle it belongs to.
struct BoundaryLoop {
  std::vector<int> vertices;
  std::vector<int> edge_triangles;  // triangle of edge vertices[i] -> vertices[i + 1 mod n]
};
std::vector<BoundaryLoop> boundary_loops(const RowMatrixX3i& triangles, int vertex_count);

// vertex -> incident triangles.
std::vector<std::vector<int>> vertex_triangles(const RowMatrixX3i& triangles, int vertex_count);

}  // namespace dh::synth
