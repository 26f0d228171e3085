// Closest point on a triangle mesh: an axis-aligned bounding-volume hierarchy over the triangles, searched
// best-first with exact point-triangle distances (Ericson, Real-Time Collision Detection §5.1.5). Exact,
// unlike a k-d tree over centroids, so ICP residuals (paper §4.2) measure the real distance to the surface.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "common/mesh.h"
#include "common/mesh_normals.h"

namespace dh {

// Where on triangle `triangle` the closest point lies: the face interior, one of its edges, or a vertex.
enum class TriangleFeature { Face, Edge, Vertex };

struct ClosestPointHit {
  int triangle = -1;                      // -1 when nothing within the search radius
  Eigen::Vector3f point = Eigen::Vector3f::Zero();
  Eigen::Vector3f barycentric = Eigen::Vector3f::Zero();  // weights of the triangle's corners 0, 1, 2
  float distance_squared = std::numeric_limits<float>::infinity();
  TriangleFeature feature = TriangleFeature::Face;
  int feature_index = -1;  // Edge: e (corners e, e+1 mod 3); Vertex: corner c
};

// Closest point to p on triangle abc; `barycentric` gets its weights.
Eigen::Vector3f closest_point_on_triangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                                          const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                                          Eigen::Vector3f* barycentric);

class TriangleBvh {
 public:
  TriangleBvh() = default;
  // positions: V × 3, triangles: F × 3. Copies what it needs; degenerate triangles are kept (their
  // closest point is still well defined).
  TriangleBvh(const RowMatrixX3f& positions, const RowMatrixX3i& triangles);

  // Closest point to p among triangles within sqrt(max_distance_squared). Thread-safe (const).
  ClosestPointHit closest(const Eigen::Vector3f& p,
                          float max_distance_squared = std::numeric_limits<float>::infinity()) const;
  // Same, seeded with a triangle likely to be close (e.g. last iteration's): its distance bounds the
  // search from the start, which prunes most of the tree when the point moved little.
  ClosestPointHit closest_with_hint(const Eigen::Vector3f& p, int hint_triangle) const;

  int triangle_count() const { return static_cast<int>(tri_.size()); }

 private:
  struct Node {
    Eigen::Vector3f lo = Eigen::Vector3f::Zero(), hi = Eigen::Vector3f::Zero();
    int first = 0, count = 0;  // leaf: tri_order_[first .. first+count); inner: count = 0
    int left = -1, right = -1;
  };
  // A triangle as the build sorts it: its centroid and bounds carried along, so that each level reads them
  // in order rather than through the triangle ids.
  struct BuildItem {
    Eigen::Vector3f centroid, lo, hi;
    int id;
  };
  int build(int first, int count, std::vector<BuildItem>& items);

  std::vector<Eigen::Matrix3f> tri_;       // by triangle id; columns = corners a, b, c
  std::vector<int> tri_order_;             // leaf ranges index this; values are triangle ids
  std::vector<Eigen::Matrix3f> leaf_tri_;  // tri_ in tri_order_'s order: a leaf's triangles side by side
  std::vector<Node> nodes_;
};


// A mesh ready for closest-point queries: BVH, face normals, and which triangle edges lie on the mesh
// boundary (an edge used by one triangle), so ICP can reject closest points that land on the rim of a
// hole or of the scanned area — there the true surface is missing, not near.
struct MeshSurface {
  RowMatrixX3f positions;     // V × 3
  RowMatrixX3i triangles;     // F × 3
  RowMatrixX3f face_normals;  // F × 3 unit
  RowMatrixX3f normals;       // V × 3 unit, area weighted
  std::vector<std::uint8_t> boundary_edge;    // 3F: edge e of triangle f (corners e, e+1) is on the boundary
  std::vector<std::uint8_t> boundary_vertex;  // V
  TriangleBvh bvh;

  MeshSurface() = default;
  MeshSurface(const RowMatrixX3f& positions, const RowMatrixX3i& triangles);
  // True when the hit lies on a boundary edge or boundary vertex of the mesh.
  bool on_boundary(const ClosestPointHit& hit) const;
  // Normal at a hit: barycentric blend of the vertex normals (smooth for point-to-plane steps).
  Eigen::Vector3f normal_at(const ClosestPointHit& hit) const;
};

}  // namespace dh
