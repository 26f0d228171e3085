// Exact closest point on a triangle mesh via an AABB tree (see closest_point.h).
#include "dense/closest_point.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>

namespace dh {

// Ericson, Real-Time Collision Detection, §5.1.5 "Closest point on triangle to point": Voronoi regions
// of the vertices, then of the edges, else the face.
Eigen::Vector3f closest_point_on_triangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                                          const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                                          Eigen::Vector3f* bary) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    *bary = {1, 0, 0};
    return a;
  }
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    *bary = {0, 1, 0};
    return b;
  }
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const float v = d1 / (d1 - d3);
    *bary = {1 - v, v, 0};
    return a + v * ab;
  }
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    *bary = {0, 0, 1};
    return c;
  }
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const float w = d2 / (d2 - d6);
    *bary = {1 - w, 0, w};
    return a + w * ac;
  }
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const float w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    *bary = {0, 1 - w, w};
    return b + w * (c - b);
  }
  const float denom = va + vb + vc;
  if (!(denom > 0)) {  // degenerate triangle: fall back to its vertex nearest p
    const float da = (p - a).squaredNorm(), db = (p - b).squaredNorm(), dc = (p - c).squaredNorm();
    if (da <= db && da <= dc) {
      *bary = {1, 0, 0};
      return a;
    }
    if (db <= dc) {
      *bary = {0, 1, 0};
      return b;
    }
    *bary = {0, 0, 1};
    return c;
  }
  const float v = vb / denom, w = vc / denom;
  *bary = {1 - v - w, v, w};
  return a + ab * v + ac * w;
}

TriangleBvh::TriangleBvh(const RowMatrixX3f& positions, const RowMatrixX3i& triangles) {
  const int f = static_cast<int>(triangles.rows());
  tri_.resize(f);
  std::vector<Eigen::Vector3f> centroids(f);
  for (int i = 0; i < f; ++i) {
    for (int c = 0; c < 3; ++c) tri_[i].col(c) = positions.row(triangles(i, c)).transpose();
    centroids[i] = tri_[i].rowwise().mean();
  }
  tri_order_.resize(f);
  std::iota(tri_order_.begin(), tri_order_.end(), 0);
  nodes_.reserve(2 * static_cast<size_t>(f) / 4 + 2);
  if (f > 0) build(0, f, centroids);
}

int TriangleBvh::build(int first, int count, std::vector<Eigen::Vector3f>& centroids) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back({});
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  Eigen::Vector3f clo = lo, chi = hi;
  for (int i = first; i < first + count; ++i) {
    const Eigen::Matrix3f& t = tri_[tri_order_[i]];
    lo = lo.cwiseMin(t.rowwise().minCoeff());
    hi = hi.cwiseMax(t.rowwise().maxCoeff());
    clo = clo.cwiseMin(centroids[tri_order_[i]]);
    chi = chi.cwiseMax(centroids[tri_order_[i]]);
  }
  nodes_[id].lo = lo;
  nodes_[id].hi = hi;
  constexpr int kLeafSize = 4;
  if (count <= kLeafSize) {
    nodes_[id].first = first;
    nodes_[id].count = count;
    return id;
  }
  int axis = 0;
  (chi - clo).maxCoeff(&axis);
  const int mid = first + count / 2;  // median split: balanced, deterministic
  std::nth_element(tri_order_.begin() + first, tri_order_.begin() + mid, tri_order_.begin() + first + count,
                   [&](int a, int b) {
                     if (centroids[a][axis] != centroids[b][axis]) return centroids[a][axis] < centroids[b][axis];
                     return a < b;
                   });
  const int left = build(first, mid - first, centroids);
  const int right = build(mid, first + count - mid, centroids);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

namespace {
float box_distance_squared(const Eigen::Vector3f& p, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  const Eigen::Vector3f d = (lo - p).cwiseMax(p - hi).cwiseMax(0.0f);
  return d.squaredNorm();
}
}  // namespace

ClosestPointHit TriangleBvh::closest_with_hint(const Eigen::Vector3f& p, int hint) const {
  if (hint < 0 || hint >= triangle_count()) return closest(p);
  Eigen::Vector3f bary;
  const Eigen::Vector3f q = closest_point_on_triangle(p, tri_[hint].col(0), tri_[hint].col(1), tri_[hint].col(2), &bary);
  // A bound a hair above the hint's distance, so the hint itself (or an equal one) is found again by the
  // search and the result does not depend on the hint.
  const float d = (q - p).squaredNorm();
  return closest(p, d * (1 + 1e-5f) + 1e-12f);
}

ClosestPointHit TriangleBvh::closest(const Eigen::Vector3f& p, float max_distance_squared) const {
  ClosestPointHit best;
  best.distance_squared = max_distance_squared;
  if (nodes_.empty()) return best;
  // Depth-first, nearer child first, pruning boxes farther than the best hit so far.
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (box_distance_squared(p, n.lo, n.hi) >= best.distance_squared) continue;
    if (n.count > 0) {
      for (int i = n.first; i < n.first + n.count; ++i) {
        const int t = tri_order_[i];
        Eigen::Vector3f bary;
        const Eigen::Vector3f q = closest_point_on_triangle(p, tri_[t].col(0), tri_[t].col(1), tri_[t].col(2), &bary);
        const float d = (q - p).squaredNorm();
        if (d < best.distance_squared || (d == best.distance_squared && best.triangle >= 0 && t < best.triangle)) {
          best.distance_squared = d;
          best.triangle = t;
          best.point = q;
          best.barycentric = bary;
        }
      }
      continue;
    }
    const float dl = box_distance_squared(p, nodes_[n.left].lo, nodes_[n.left].hi);
    const float dr = box_distance_squared(p, nodes_[n.right].lo, nodes_[n.right].hi);
    if (dl < dr) {
      stack[top++] = n.right;
      stack[top++] = n.left;
    } else {
      stack[top++] = n.left;
      stack[top++] = n.right;
    }
  }
  if (best.triangle >= 0) {
    const Eigen::Vector3f& b = best.barycentric;
    const int zeros = (b[0] == 0) + (b[1] == 0) + (b[2] == 0);
    if (zeros >= 2) {
      best.feature = TriangleFeature::Vertex;
      best.feature_index = b[0] != 0 ? 0 : (b[1] != 0 ? 1 : 2);
    } else if (zeros == 1) {
      best.feature = TriangleFeature::Edge;
      // edge e joins corners e and e+1: the zero weight is the corner opposite it
      best.feature_index = b[2] == 0 ? 0 : (b[0] == 0 ? 1 : 2);
    } else {
      best.feature = TriangleFeature::Face;
      best.feature_index = -1;
    }
  }
  return best;
}

MeshSurface::MeshSurface(const RowMatrixX3f& p, const RowMatrixX3i& t)
    : positions(p), triangles(t), bvh(p, t) {
  const Eigen::Index f = t.rows();
  face_normals = triangle_normals(p, t);
  normals = vertex_normals(p, t);
  // An undirected edge used by exactly one triangle is a boundary edge.
  std::vector<std::pair<std::uint64_t, int>> edges;
  edges.reserve(3 * f);
  for (Eigen::Index i = 0; i < f; ++i)
    for (int e = 0; e < 3; ++e) {
      const std::uint64_t a = static_cast<std::uint32_t>(t(i, e)), b = static_cast<std::uint32_t>(t(i, (e + 1) % 3));
      edges.emplace_back(std::min(a, b) << 32 | std::max(a, b), static_cast<int>(3 * i + e));
    }
  std::sort(edges.begin(), edges.end());
  boundary_edge.assign(3 * f, 0);
  boundary_vertex.assign(p.rows(), 0);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    if (j - i == 1) {
      const int fe = edges[i].second;
      boundary_edge[fe] = 1;
      boundary_vertex[t(fe / 3, fe % 3)] = 1;
      boundary_vertex[t(fe / 3, (fe % 3 + 1) % 3)] = 1;
    }
    i = j;
  }
}

bool MeshSurface::on_boundary(const ClosestPointHit& hit) const {
  if (hit.triangle < 0) return true;
  if (hit.feature == TriangleFeature::Edge) return boundary_edge[3 * hit.triangle + hit.feature_index] != 0;
  if (hit.feature == TriangleFeature::Vertex) return boundary_vertex[triangles(hit.triangle, hit.feature_index)] != 0;
  return false;
}

Eigen::Vector3f MeshSurface::normal_at(const ClosestPointHit& hit) const {
  Eigen::Vector3f n = Eigen::Vector3f::Zero();
  for (int k = 0; k < 3; ++k) n += hit.barycentric[k] * normals.row(triangles(hit.triangle, k)).transpose();
  const float len = n.norm();
  return len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f(face_normals.row(hit.triangle).transpose());
}

}  // namespace dh
