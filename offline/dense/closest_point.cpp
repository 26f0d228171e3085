// Exact closest point on a triangle mesh via an AABB tree (see closest_point.h).
#include "dense/closest_point.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>

namespace dh {

namespace {

// The closest-point kernels on plain float triples: they run millions of times per scan fit, and written
// over Eigen's fixed-size expressions they cost ~3x more in the unoptimised sanitizer build (same code
// at -O3).
struct Vec3 {
  float x, y, z;
};
inline Vec3 load(const float* v) {
  return {v[0], v[1], v[2]};
}
inline Vec3 operator-(Vec3 a, Vec3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline float dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline Vec3 lerp(Vec3 a, Vec3 b, float t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.z + t * (b.z - a.z)};
}

struct TriangleClosest {
  Vec3 point;
  float bary[3];  // weights of the corners a, b, c
};

// Ericson, Real-Time Collision Detection, §5.1.5 "Closest point on triangle to point": Voronoi regions
// of the vertices, then of the edges, else the face.
TriangleClosest closest_on_triangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const float d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return {a, {1, 0, 0}};
  const Vec3 bp = p - b;
  const float d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return {b, {0, 1, 0}};
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const float v = d1 / (d1 - d3);
    return {lerp(a, b, v), {1 - v, v, 0}};
  }
  const Vec3 cp = p - c;
  const float d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return {c, {0, 0, 1}};
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const float w = d2 / (d2 - d6);
    return {lerp(a, c, w), {1 - w, 0, w}};
  }
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const float w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {lerp(b, c, w), {0, 1 - w, w}};
  }
  const float denom = va + vb + vc;
  if (!(denom > 0)) {  // degenerate triangle: fall back to its vertex nearest p
    const Vec3 pa = p - a, pb = p - b, pc = p - c;
    const float da = dot(pa, pa), db = dot(pb, pb), dc = dot(pc, pc);
    if (da <= db && da <= dc) return {a, {1, 0, 0}};
    if (db <= dc) return {b, {0, 1, 0}};
    return {c, {0, 0, 1}};
  }
  const float v = vb / denom, w = vc / denom;
  return {{a.x + ab.x * v + ac.x * w, a.y + ab.y * v + ac.y * w, a.z + ab.z * v + ac.z * w},
          {1 - v - w, v, w}};
}

float distance_squared(Vec3 a, Vec3 b) {
  const Vec3 d = a - b;
  return dot(d, d);
}

// Squared distance from p to the box [lo, hi] (0 inside).
float box_distance_squared(Vec3 p, const float* lo, const float* hi) {
  float d2 = 0;
  const float q[3] = {p.x, p.y, p.z};
  for (int k = 0; k < 3; ++k) {
    const float d = q[k] < lo[k] ? lo[k] - q[k] : (q[k] > hi[k] ? q[k] - hi[k] : 0.0f);
    d2 += d * d;
  }
  return d2;
}

}  // namespace

Eigen::Vector3f closest_point_on_triangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                                          const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                                          Eigen::Vector3f* bary) {
  const TriangleClosest r =
      closest_on_triangle(load(p.data()), load(a.data()), load(b.data()), load(c.data()));
  *bary = {r.bary[0], r.bary[1], r.bary[2]};
  return {r.point.x, r.point.y, r.point.z};
}

TriangleBvh::TriangleBvh(const RowMatrixX3f& positions, const RowMatrixX3i& triangles) {
  const int f = static_cast<int>(triangles.rows());
  tri_.resize(f);
  std::vector<BuildItem> items(f);
  for (int i = 0; i < f; ++i) {
    for (int c = 0; c < 3; ++c) tri_[i].col(c) = positions.row(triangles(i, c)).transpose();
    items[i] = {tri_[i].rowwise().mean(), tri_[i].rowwise().minCoeff(), tri_[i].rowwise().maxCoeff(), i};
  }
  nodes_.reserve(2 * static_cast<size_t>(f) / 4 + 2);
  if (f > 0) build(0, f, items);
  tri_order_.resize(f);
  leaf_tri_.resize(f);
  for (int i = 0; i < f; ++i) tri_order_[i] = items[i].id, leaf_tri_[i] = tri_[items[i].id];
}

int TriangleBvh::build(int first, int count, std::vector<BuildItem>& items) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back({});
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  Eigen::Vector3f clo = lo, chi = hi;
  for (int i = first; i < first + count; ++i) {
    const BuildItem& t = items[i];
    lo = lo.cwiseMin(t.lo);
    hi = hi.cwiseMax(t.hi);
    clo = clo.cwiseMin(t.centroid);
    chi = chi.cwiseMax(t.centroid);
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
  std::nth_element(items.begin() + first, items.begin() + mid, items.begin() + first + count,
                   [&](const BuildItem& a, const BuildItem& b) {
                     const float ca = a.centroid[axis], cb = b.centroid[axis];
                     if (ca != cb) return ca < cb;
                     return a.id < b.id;
                   });
  const int left = build(first, mid - first, items);
  const int right = build(mid, first + count - mid, items);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

ClosestPointHit TriangleBvh::closest_with_hint(const Eigen::Vector3f& p, int hint) const {
  if (hint < 0 || hint >= triangle_count()) return closest(p);
  const float* t = tri_[hint].data();  // column-major: corners at t, t + 3, t + 6
  const Vec3 q = load(p.data());
  // A bound a hair above the hint's distance, so the hint itself (or an equal one) is found again by the
  // search and the result does not depend on the hint.
  const float d = distance_squared(closest_on_triangle(q, load(t), load(t + 3), load(t + 6)).point, q);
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
  const Vec3 q = load(p.data());
  TriangleClosest found{};
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (box_distance_squared(q, n.lo.data(), n.hi.data()) >= best.distance_squared) continue;
    if (n.count > 0) {
      for (int i = n.first; i < n.first + n.count; ++i) {
        const int t = tri_order_[i];
        const float* corners = leaf_tri_[i].data();  // column-major: corners at +0, +3, +6
        const TriangleClosest c = closest_on_triangle(q, load(corners), load(corners + 3), load(corners + 6));
        const float d = distance_squared(c.point, q);
        if (d < best.distance_squared || (d == best.distance_squared && best.triangle >= 0 && t < best.triangle)) {
          best.distance_squared = d;
          best.triangle = t;
          found = c;
        }
      }
      continue;
    }
    const Node& l = nodes_[n.left];
    const Node& r = nodes_[n.right];
    const float dl = box_distance_squared(q, l.lo.data(), l.hi.data());
    const float dr = box_distance_squared(q, r.lo.data(), r.hi.data());
    if (dl < dr) {
      stack[top++] = n.right;
      stack[top++] = n.left;
    } else {
      stack[top++] = n.left;
      stack[top++] = n.right;
    }
  }
  if (best.triangle >= 0) {
    best.point = {found.point.x, found.point.y, found.point.z};
    best.barycentric = {found.bary[0], found.bary[1], found.bary[2]};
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
