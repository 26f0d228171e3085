// Affine normal transfer (paper §4.2, Fig. 3; see normal_transfer.h).
#include "dense/normal_transfer.h"

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <nanoflann.hpp>

#include "common/error.h"
#include "common/mesh_adjacency.h"
#include "common/mesh_boundary.h"
#include "common/mesh_normals.h"
#include "common/parallel_for.h"
#include "common/surface_distance.h"
#include "dense/closest_point.h"
#include "dense/normal_slide.h"
#include "dense/ray_caster.h"

namespace dh {
namespace {

struct PointCloud {
  std::vector<Eigen::Vector3d> pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return pts[i][static_cast<int>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud>, PointCloud, 3>;

// The system of Fig. 3 on one facet, affine in (α, β): with γ = 1 − α − β,
//   H(α, β) = C + α e1 + β e2,  N(α, β) = N_C + α n1 + β n2,  F(α, β, t) = H + t N − M,
// e1 = A − C, e2 = B − C, n1 = N_A − N_C, n2 = N_B − N_C. On plain doubles: it is solved ~10⁶ times per
// build, and over Eigen's fixed-size expressions it costs several times more in the sanitizer build.
struct Vec3d {
  double x, y, z;
};
Vec3d operator+(Vec3d a, Vec3d b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
Vec3d operator-(Vec3d a, Vec3d b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
Vec3d operator*(double s, Vec3d a) {
  return {s * a.x, s * a.y, s * a.z};
}
double dot(Vec3d a, Vec3d b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
Vec3d cross(Vec3d a, Vec3d b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double norm(Vec3d a) {
  return std::sqrt(dot(a, a));
}
Vec3d col(const Eigen::Matrix3d& m, int c) {
  return {m(0, c), m(1, c), m(2, c)};
}
bool finite(Vec3d a) {
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

// Solves [c0 c1 c2] x = b by Cramer's rule: non-finite when the matrix is singular.
Vec3d solve3(Vec3d c0, Vec3d c1, Vec3d c2, Vec3d b) {
  const Vec3d c12 = cross(c1, c2);
  const double det = dot(c0, c12);
  return (1.0 / det) * Vec3d{dot(b, c12), dot(c0, cross(b, c2)), dot(c0, cross(c1, b))};
}

struct FacetSystem {
  Vec3d c, e1, e2, nc, n1, n2, m;
  Vec3d normal(double a, double b) const { return nc + a * n1 + b * n2; }
  Vec3d residual(Vec3d x) const { return c + x.x * e1 + x.y * e2 + x.z * normal(x.x, x.y) - m; }
};

// The ray caster of viseme j's scan; an error names the scan (its `name`, else its index).
RayCaster scan_ray_caster(const TransferViseme& vis, int j) {
  try {
    return RayCaster(*vis.positions, *vis.triangles);
  } catch (const Error& e) {
    throw Error((vis.name.empty() ? "viseme #" + std::to_string(j) : vis.name) +
                ": cannot transfer onto this scan: " + e.what());
  }
}

}  // namespace

bool solve_facet_coordinates(const Eigen::Vector3d& M, const Eigen::Matrix3d& P, const Eigen::Matrix3d& N,
                             int iterations, double* alpha, double* beta, double* t) {
  FacetSystem sys;
  sys.c = col(P, 2);
  sys.e1 = col(P, 0) - sys.c;
  sys.e2 = col(P, 1) - sys.c;
  sys.nc = col(N, 2);
  sys.n1 = col(N, 0) - sys.nc;
  sys.n2 = col(N, 1) - sys.nc;
  sys.m = {M[0], M[1], M[2]};
  const double scale = std::max({norm(sys.e1), norm(sys.e2), 1e-9});
  const double tol = 1e-9 * scale + 1e-12 * norm(sys.m);
  // Starts: the orthogonal projection of M on the facet plane (exact when the normals are all equal),
  // the centroid, and points near each corner.
  std::array<Vec3d, 5> starts = {Vec3d{0, 0, 0}, Vec3d{1.0 / 3, 1.0 / 3, 0}, Vec3d{0.8, 0.1, 0},
                                 Vec3d{0.1, 0.8, 0}, Vec3d{0.1, 0.1, 0}};
  size_t first_start = 1;
  {
    const Vec3d fn = cross(sys.e1, sys.e2);
    const Vec3d x = solve3(sys.e1, sys.e2, fn, sys.m - sys.c);
    const double denom = dot(sys.normal(x.x, x.y), (1.0 / norm(fn)) * fn);
    const double t0 = std::abs(denom) > 1e-9 ? x.z * norm(fn) / denom : 0.0;
    if (finite(x)) starts[0] = {x.x, x.y, t0}, first_start = 0;
  }
  for (size_t s = first_start; s < starts.size(); ++s) {
    Vec3d x = starts[s];
    Vec3d F = sys.residual(x);
    double f = dot(F, F);
    for (int it = 0; it < iterations && std::sqrt(f) > tol; ++it) {
      // Jacobian columns ∂F/∂α, ∂F/∂β, ∂F/∂t.
      const Vec3d dx = solve3(sys.e1 + x.z * sys.n1, sys.e2 + x.z * sys.n2, sys.normal(x.x, x.y), -1.0 * F);
      if (!finite(dx)) break;
      // Backtracking: halve the step until ‖F‖² decreases.
      double step = 1;
      bool improved = false;
      for (int ls = 0; ls < 30; ++ls, step *= 0.5) {
        const Vec3d xn = x + step * dx;
        const Vec3d Fn = sys.residual(xn);
        if (dot(Fn, Fn) < f) {
          x = xn, F = Fn, f = dot(Fn, Fn);
          improved = true;
          break;
        }
      }
      if (!improved) break;
    }
    if (std::sqrt(f) <= tol * 10 + 1e-7) {
      *alpha = x.x, *beta = x.y, *t = x.z;
      return true;
    }
  }
  return false;
}

std::vector<FacetCoordinates> attach_to_sparse_mesh(const RowMatrixX3f& vertices,
                                                    const Eigen::MatrixX3d& sparse,
                                                    const Eigen::MatrixX3d& sparse_normals,
                                                    const SparseTriangles& tris, const NormalTransferOptions& opt,
                                                    int threads, const std::vector<std::uint8_t>* extrapolate) {
  const int nf = static_cast<int>(tris.rows());
  PointCloud cloud;
  for (int f = 0; f < nf; ++f)
    cloud.pts.push_back((sparse.row(tris(f, 0)) + sparse.row(tris(f, 1)) + sparse.row(tris(f, 2))).transpose() / 3);
  std::vector<FacetCoordinates> out(vertices.rows());
  if (nf == 0) return out;
  KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(8));
  tree.buildIndex();
  const size_t k = std::min<size_t>(opt.candidate_facets, nf);
  // No facet can take a vertex farther than this from every centroid: |HM| ≤ max_attach_distance, and H
  // lies in the facet (or, extrapolated, within max_extrapolation_mm of it), whose corners lie within
  // `reach` of its centroid. Far vertices (the back of the head, the neck) skip the Newton solves.
  double reach = 0;
  for (int f = 0; f < nf; ++f)
    for (int j = 0; j < 3; ++j) reach = std::max(reach, (sparse.row(tris(f, j)).transpose() - cloud.pts[f]).norm());
  const double extra = extrapolate ? opt.max_extrapolation_mm : 0.0;
  const double farthest = opt.max_attach_distance + extra + reach + 1.0;  // + 1 mm: the inside tolerance
  // Every vertex is independent: a fixed split into chunks, so the result does not depend on the threads.
  constexpr int kChunks = 16;
  const int n = static_cast<int>(vertices.rows());
  parallel_for(kChunks, threads, [&](int chunk) {
    const auto [begin, end] = chunk_range(n, kChunks, chunk);
    std::vector<std::uint32_t> idx(k);
    std::vector<double> d2(k);
    for (int v = begin; v < end; ++v) {
      const Eigen::Vector3d M = vertices.row(v).cast<double>().transpose();
      const size_t found = tree.knnSearch(M.data(), k, idx.data(), d2.data());
      if (found == 0 || d2[0] > farthest * farthest) continue;
      const bool may_extrapolate = extrapolate && (*extrapolate)[v];
      // Best facet inside (smallest |HM|); for a vertex that may extrapolate, also the facet whose plane point
      // H is nearest to it (used when no facet contains the vertex).
      FacetCoordinates inside, outside;
      inside.distance = std::numeric_limits<double>::infinity();
      double outside_gap = std::numeric_limits<double>::infinity();
      for (size_t c = 0; c < found; ++c) {
        const int f = static_cast<int>(idx[c]);
        Eigen::Matrix3d P, N;
        for (int j = 0; j < 3; ++j) {
          P.col(j) = sparse.row(tris(f, j)).transpose();
          N.col(j) = sparse_normals.row(tris(f, j)).transpose();
        }
        double a, b, t;
        if (!solve_facet_coordinates(M, P, N, opt.newton_iterations, &a, &b, &t)) continue;
        const double g = 1 - a - b;
        const Eigen::Vector3d H = P * Eigen::Vector3d(a, b, g);
        const double dist = (M - H).norm();
        if (a >= -opt.inside_tolerance && b >= -opt.inside_tolerance && g >= -opt.inside_tolerance) {
          if (dist < inside.distance || (dist == inside.distance && f < inside.facet)) inside = {f, a, b, t, dist, false};
        } else if (may_extrapolate) {
          const Eigen::Vector3f Hf = H.cast<float>();
          Eigen::Vector3f unused;
          const double gap = (closest_point_on_triangle(Hf, P.col(0).cast<float>(), P.col(1).cast<float>(),
                                                        P.col(2).cast<float>(), &unused) - Hf).norm();
          if (gap < outside_gap || (gap == outside_gap && f < outside.facet))
            outside_gap = gap, outside = {f, a, b, t, dist, true};
        }
      }
      if (inside.facet >= 0 && inside.distance <= opt.max_attach_distance)
        out[v] = inside;
      else if (outside.facet >= 0 && outside_gap <= opt.max_extrapolation_mm && outside.distance <= opt.max_attach_distance)
        out[v] = outside;
    }
  });
  return out;
}

namespace {

// Closest points of segments p0 + s(p1 − p0) and q0 + u(q1 − q0), s, u ∈ [0, 1] (Ericson, Real-Time
// Collision Detection §5.1.9). Returns the point on the second segment and sets the squared distance.
Eigen::Vector3d closest_on_second_segment(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                          const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, double* d2) {
  const Eigen::Vector3d d1 = p1 - p0, dq = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = dq.squaredNorm(), f = dq.dot(r);
  double sp = 0, u = 0;
  if (a <= 1e-18 && e <= 1e-18) {
    sp = u = 0;
  } else if (a <= 1e-18) {
    u = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-18) {
      sp = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(dq), denom = a * e - b * b;
      sp = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      u = (b * sp + f) / e;
      if (u < 0) u = 0, sp = std::clamp(-c / a, 0.0, 1.0);
      else if (u > 1) u = 1, sp = std::clamp((b - c) / a, 0.0, 1.0);
    }
  }
  const Eigen::Vector3d cq = q0 + u * dq;
  *d2 = (p0 + sp * d1 - cq).squaredNorm();
  return cq;
}

// The reference's mouth rim (NormalTransferOptions::follow_rim): the vertices of its largest boundary loop
// other than the border (the loop with the largest extent) that is at least `min_opening_mm` across and
// more than half covered; with each rim vertex's neighbours along the loop, in the order its edges run.
// One loop only: a scan's hole inside the sparse coverage is no rim (on the sample a 9-vertex hole
// next to the lips counted as rim, snapped onto no viseme's boundary, was filled from the fall-off).
struct MouthRim {
  std::vector<std::uint8_t> on_rim;    // V
  std::vector<int> previous, next;     // V: loop neighbours of a rim vertex (−1 elsewhere)
  std::vector<std::vector<int>> loops;  // the rim's loop, vertices in the order its edges run
  // The lip band (NormalTransferOptions::lip_band_of_mouth_width): surface distance from the rim (mm, +inf
  // beyond the band; empty when the band is off).
  std::vector<double> band_distance;
};

MouthRim mouth_rim(const RowMatrixX3f& vertices, const RowMatrixX3i& triangles,
                   const std::vector<FacetCoordinates>& coordinates, double min_opening_mm) {
  const std::vector<BoundaryLoop> loops = boundary_loops(triangles, static_cast<int>(vertices.rows()));
  std::vector<double> extent(loops.size(), 0.0);
  for (size_t l = 0; l < loops.size(); ++l) {
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
    for (int v : loops[l].vertices) lo = lo.cwiseMin(vertices.row(v).transpose()), hi = hi.cwiseMax(vertices.row(v).transpose());
    extent[l] = (hi - lo).norm();
  }
  const size_t border = std::max_element(extent.begin(), extent.end()) - extent.begin();
  MouthRim rim;
  rim.on_rim.assign(vertices.rows(), 0);
  rim.previous.assign(vertices.rows(), -1);
  rim.next.assign(vertices.rows(), -1);
  int mouth = -1;
  for (size_t l = 0; l < loops.size(); ++l) {
    if (l == border || extent[l] < min_opening_mm) continue;
    size_t covered = 0;
    for (int v : loops[l].vertices) covered += coordinates[v].facet >= 0;
    if (2 * covered <= loops[l].vertices.size()) continue;
    if (mouth < 0 || extent[l] > extent[mouth]) mouth = static_cast<int>(l);
  }
  if (mouth < 0) return rim;
  const std::vector<int>& loop = loops[mouth].vertices;
  rim.loops.push_back(loop);
  const size_t n = loop.size();
  for (size_t k = 0; k < n; ++k) {
    rim.on_rim[loop[k]] = 1;
    rim.previous[loop[k]] = loop[(k + n - 1) % n];
    rim.next[loop[k]] = loop[(k + 1) % n];
  }
  return rim;
}

// The largest distance between two of the loop's vertices (mm): the mouth's width, corner to corner.
double widest_span(const RowMatrixX3f& vertices, const std::vector<int>& loop) {
  double widest = 0;
  for (size_t i = 0; i < loop.size(); ++i)
    for (size_t j = i + 1; j < loop.size(); ++j)
      widest = std::max(widest, static_cast<double>((vertices.row(loop[i]) - vertices.row(loop[j])).norm()));
  return widest;
}

// Fills rim.band_distance: the surface distance from the rim, up to `width` mm.
void lip_band(const RowMatrixX3f& vertices, const RowMatrixX3i& triangles, double width, MouthRim* rim) {
  std::vector<int> rim_vertices;
  for (Eigen::Index v = 0; v < vertices.rows(); ++v)
    if (rim->on_rim[v]) rim_vertices.push_back(static_cast<int>(v));
  rim->band_distance = surface_distance(vertices, triangles, rim_vertices, width);
}

// A viseme scan's boundary as closed polylines (head frame), each in the order its edges run, with the arc
// length from the loop's first point to each point (arc[l].back(): the loop's length).
struct ScanBoundary {
  std::vector<std::vector<Eigen::Vector3d>> points;
  std::vector<std::vector<double>> arc;  // points[l].size() + 1 entries
};

// A place on a ScanBoundary: the loop, the arc length along it, the point.
struct BoundaryPlace {
  int loop = -1;  // -1: none
  double arc = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

ScanBoundary scan_boundary(const RowMatrixX3f& positions, const RowMatrixX3i& triangles) {
  ScanBoundary out;
  for (const BoundaryLoop& loop : boundary_loops(triangles, static_cast<int>(positions.rows()))) {
    const size_t n = loop.vertices.size();
    std::vector<Eigen::Vector3d> pts(n);
    std::vector<double> arc(n + 1, 0.0);
    for (size_t i = 0; i < n; ++i) pts[i] = positions.row(loop.vertices[i]).cast<double>().transpose();
    for (size_t i = 0; i < n; ++i) arc[i + 1] = arc[i] + (pts[(i + 1) % n] - pts[i]).norm();
    out.points.push_back(std::move(pts));
    out.arc.push_back(std::move(arc));
  }
  return out;
}

// The point at arc length `arc` (taken modulo the loop's length) along loop `l`.
Eigen::Vector3d point_along(const ScanBoundary& b, int l, double arc) {
  const std::vector<double>& a = b.arc[l];
  const std::vector<Eigen::Vector3d>& p = b.points[l];
  const double length = a.back();
  if (length <= 0) return p[0];
  arc = std::fmod(arc, length);
  if (arc < 0) arc += length;
  const size_t i = std::min<size_t>(std::upper_bound(a.begin(), a.end(), arc) - a.begin() - 1, p.size() - 1);
  const double seg = a[i + 1] - a[i];
  const double u = seg > 0 ? (arc - a[i]) / seg : 0.0;
  return p[i] + u * (p[(i + 1) % p.size()] - p[i]);
}

// The point of the scan's boundary nearest to P, among the segments that pass within rim_snap_mm of the line
// P + s·N (|s| ≤ max_hit_distance) and run the way the rim runs there (`direction`, the
// rim's predicted tangent in loop order): across the mouth, the other lip's boundary runs the opposite way,
// so where the lips nearly touch the rim cannot snap onto the other lip (measured on the sample at /m/: 6 of
// 74 rim entries 6-8 mm off, on the other lip, before this test). Nearest to P, not to the line: the line
// leans along the rim where the lip curls, and the crossing nearest to it slides with the lean (sample at
// /m/: entries 0.62 → 0.58 mm RMS, along the rim 0.48 → 0.43 mm). loop = -1: none.
BoundaryPlace nearest_boundary_point(const Eigen::Vector3d& P, const Eigen::Vector3d& N, const Eigen::Vector3d& direction,
                                     const ScanBoundary& boundary, const NormalTransferOptions& opt) {
  const Eigen::Vector3d a0 = P - opt.max_hit_distance * N, a1 = P + opt.max_hit_distance * N;
  double best = std::numeric_limits<double>::infinity();
  BoundaryPlace place;
  for (size_t l = 0; l < boundary.points.size(); ++l) {
    const std::vector<Eigen::Vector3d>& p = boundary.points[l];
    for (size_t i = 0; i < p.size(); ++i) {
      const Eigen::Vector3d &q0 = p[i], &q1 = p[(i + 1) % p.size()];
      if ((q1 - q0).dot(direction) <= 0) continue;
      double to_line = 0;
      closest_on_second_segment(a0, a1, q0, q1, &to_line);
      if (to_line > opt.rim_snap_mm * opt.rim_snap_mm) continue;
      const Eigen::Vector3d e = q1 - q0;
      const double u = std::clamp((P - q0).dot(e) / std::max(1e-12, e.squaredNorm()), 0.0, 1.0);
      const Eigen::Vector3d cq = q0 + u * e;
      const double d2 = (cq - P).squaredNorm();
      if (d2 > best) continue;
      best = d2;
      place.loop = static_cast<int>(l);
      place.arc = boundary.arc[l][i] + (cq - q0).norm();
      place.point = cq;
    }
  }
  return place;
}

// The rim entries of one viseme, smoothed along the rim: each snapped entry's place on the scan's boundary
// (arc length s) replaced by a straight-line fit of s against the reference rim's arc length r over its
// snapped neighbours within ±`window` steps on the same scan loop, evaluated at its own r. Snapping each rim
// vertex on its own slides it along the boundary by the prediction's local error (measured on the sample
// at /m/: 0.69 of the entries' 0.80 mm RMS error is along the rim, partly jitter from vertex to vertex);
// the fit keeps the stretch of the lip and removes the jitter (window 5: 0.64 mm RMS, 0.49 along).
void smooth_rim_along_boundary(const MouthRim& rim, const RowMatrixX3f& reference, const ScanBoundary& boundary,
                               int window, std::vector<BoundaryPlace>* snapped, Eigen::MatrixX3d* positions) {
  const std::vector<BoundaryPlace> raw = *snapped;
  for (const std::vector<int>& loop : rim.loops) {
    const int n = static_cast<int>(loop.size());
    std::vector<double> r(n, 0.0);  // reference arc length along the rim
    for (int k = 1; k < n; ++k) r[k] = r[k - 1] + (reference.row(loop[k]) - reference.row(loop[k - 1])).norm();
    const double ref_length = r[n - 1] + (reference.row(loop[0]) - reference.row(loop[n - 1])).norm();
    for (int k = 0; k < n; ++k) {
      const BoundaryPlace& here = raw[loop[k]];
      if (here.loop < 0) continue;
      const double length = boundary.arc[here.loop].back();
      double sw = 0, sr = 0, ss = 0, srr = 0, srs = 0;
      for (int g = -window; g <= window; ++g) {
        const BoundaryPlace& there = raw[loop[(k + g + n) % n]];
        if (there.loop != here.loop) continue;
        // Arc lengths relative to this vertex's, unwrapped around the loops.
        double dr = r[(k + g + n) % n] - r[k];
        if (dr > ref_length / 2) dr -= ref_length;
        if (dr < -ref_length / 2) dr += ref_length;
        double ds = std::fmod(there.arc - here.arc, length);
        if (ds > length / 2) ds -= length;
        if (ds < -length / 2) ds += length;
        sw += 1, sr += dr, ss += ds, srr += dr * dr, srs += dr * ds;
      }
      if (sw < 3) continue;
      const double var = srr - sr * sr / sw;
      const double slope = var > 1e-12 ? (srs - sr * ss / sw) / var : 0.0;
      const double ds0 = (ss - slope * sr) / sw;  // the line at this vertex (dr = 0)
      BoundaryPlace& out = (*snapped)[loop[k]];
      out.arc = here.arc + ds0;
      out.point = point_along(boundary, here.loop, out.arc);
      positions->row(loop[k]) = out.point.transpose();
    }
  }
}

// Per marker, the deformation gradient from the reference's sparse mesh to a viseme's (3 × 3): the least
// squares map of its edges e = X_i − X_k onto e′ = X′_i − X′_k, with a ridge of `ridge` × their mean
// squared length towards the identity (for the normal, which the edges on the skin do not span, and
// against the dots' noise). A marker with fewer than 2 neighbours keeps the identity.
std::vector<Eigen::Matrix3d> marker_gradients(const Eigen::MatrixX3d& reference, const Eigen::MatrixX3d& viseme,
                                              const SparseTriangles& tris, double ridge) {
  const std::vector<std::vector<int>> neighbours = vertex_neighbours(tris, reference.rows());
  std::vector<Eigen::Matrix3d> gradients(reference.rows(), Eigen::Matrix3d::Identity());
  for (Eigen::Index k = 0; k < reference.rows(); ++k) {
    if (neighbours[k].size() < 2) continue;
    Eigen::Matrix3d ee = Eigen::Matrix3d::Zero(), fe = Eigen::Matrix3d::Zero();
    for (int i : neighbours[k]) {
      const Eigen::Vector3d e = (reference.row(i) - reference.row(k)).transpose();
      const Eigen::Vector3d f = (viseme.row(i) - viseme.row(k)).transpose();
      ee += e * e.transpose();
      fe += f * e.transpose();
    }
    const double mu = ridge * ee.trace() / static_cast<double>(neighbours[k].size());
    gradients[k] = (fe + mu * Eigen::Matrix3d::Identity()) * (ee + mu * Eigen::Matrix3d::Identity()).inverse();
  }
  return gradients;
}

// The reference as every viseme's lines need it: its sparse mesh and that mesh's normals, and its scan's
// vertex normals smoothed (normal_smoothing_rings; empty without the scan's triangles).
struct ReferenceFrame {
  const Eigen::MatrixX3d* sparse = nullptr;
  Eigen::MatrixX3d sparse_normals;
  RowMatrixX3f vertex_normals;
};

ReferenceFrame reference_frame(const TransferViseme& reference, const SparseTriangles& tris,
                               const NormalTransferOptions& opt) {
  ReferenceFrame r;
  r.sparse = &reference.sparse;
  r.sparse_normals = sparse_vertex_normals(reference.sparse, tris);
  if (reference.triangles)
    r.vertex_normals = smoothed_vertex_normals(
        *reference.triangles, vertex_normals(*reference.positions, *reference.triangles), opt.normal_smoothing_rings);
  return r;
}

// One viseme's sparse mesh as the lines see it: its markers and their normals, and (blend_marker_gradients)
// each marker's gradient from the reference's.
struct SparseView {
  const Eigen::MatrixX3d* sparse = nullptr;
  Eigen::MatrixX3d normals;
  std::vector<Eigen::Matrix3d> gradients;  // empty = the plain affine transfer
};

// The search line of a reference vertex in a viseme, and the normal the scan should show where it crosses.
struct PredictedLine {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero(), direction = Eigen::Vector3d::Zero();
  Eigen::Vector3d expected_normal = Eigen::Vector3d::Zero();  // zero = unknown (no test)
  bool valid = false;
};

// Where the transfer puts reference vertex `vertex`, with facet coordinates c, on a viseme's sparse mesh:
// the search line's origin P′ = H′ + t·N′ (t from the reference, N′ blended like N there; H′ the affine
// transfer's point, or with the markers' gradients that point moved by gradient_share × Σ_k w_k G_k (H −
// A_k), H and A_k on the reference's sparse mesh) and unit
// direction N′. Its expected normal is the reference vertex's, turned as N turns into N′. False where the
// blended normal vanishes. Searching from P′ rather than H′ is the same line, but where the skin lies off
// the sparse facet (lips, nose) the nearest crossing to H′ can be another sheet of skin; the one nearest to
// P′ is the same sheet.
bool predicted_line(const FacetCoordinates& c, Eigen::Index vertex, const ReferenceFrame& ref, const SparseView& view,
                    const SparseTriangles& tris, const NormalTransferOptions& opt, PredictedLine* line) {
  const Eigen::Vector3d w(c.alpha, c.beta, 1 - c.alpha - c.beta);
  Eigen::Vector3d H = Eigen::Vector3d::Zero(), H_ref = Eigen::Vector3d::Zero(), N = Eigen::Vector3d::Zero(),
                  N_ref = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const int m = tris(c.facet, k);
    H += w[k] * view.sparse->row(m).transpose();
    N += w[k] * view.normals.row(m).transpose();
    H_ref += w[k] * ref.sparse->row(m).transpose();
    N_ref += w[k] * ref.sparse_normals.row(m).transpose();
  }
  if (!view.gradients.empty())
    for (int k = 0; k < 3; ++k) {
      const int m = tris(c.facet, k);
      H += opt.gradient_share * w[k] * (view.gradients[m] * (H_ref - ref.sparse->row(m).transpose()));
    }
  if (N.norm() < 1e-12) return false;
  line->origin = H + (opt.search_from_prediction ? c.offset : 0.0) * N;
  line->direction = N.normalized();
  if (ref.vertex_normals.rows() > vertex && N_ref.norm() > 1e-12) {
    const Eigen::Quaterniond turn = Eigen::Quaterniond::FromTwoVectors(N_ref, N);
    line->expected_normal = (turn * ref.vertex_normals.row(vertex).cast<double>().transpose()).normalized();
  }
  return true;
}

// The search line of every covered reference vertex in one viseme (predicted_line); invalid elsewhere.
std::vector<PredictedLine> predicted_lines(const std::vector<FacetCoordinates>& coordinates, const ReferenceFrame& ref,
                                           const SparseView& view, const SparseTriangles& tris,
                                           const NormalTransferOptions& opt) {
  std::vector<PredictedLine> lines(coordinates.size());
  for (size_t v = 0; v < coordinates.size(); ++v)
    lines[v].valid = coordinates[v].facet >= 0 &&
                     predicted_line(coordinates[v], static_cast<Eigen::Index>(v), ref, view, tris, opt, &lines[v]);
  return lines;
}

// The rim's entries of one viseme: each rim vertex snapped onto the viseme's boundary (none near: the
// lips are closed there and the entry stays missing), then smoothed along it. Returns the hits.
int snap_rim(const MouthRim& rim, const RowMatrixX3f& reference, const std::vector<PredictedLine>& lines,
             const ScanBoundary& boundary, const NormalTransferOptions& opt, Eigen::MatrixX3d* pos,
             std::vector<std::uint8_t>* present, int* snapped_count, int* hidden_count) {
  const Eigen::Index V = reference.rows();
  std::vector<BoundaryPlace> snapped(V);
  // The rim's predicted tangent at vertex v, in loop order: from its loop neighbours' predicted points.
  auto rim_direction = [&](Eigen::Index v) {
    Eigen::Vector3d ends[2];
    const int around[2] = {rim.previous[v], rim.next[v]};
    for (int e = 0; e < 2; ++e)  // a neighbour not transferred: its own place
      ends[e] = lines[around[e]].valid ? lines[around[e]].origin : Eigen::Vector3d(reference.row(around[e]).cast<double>());
    return Eigen::Vector3d(ends[1] - ends[0]);
  };
  int hits = 0;
  for (Eigen::Index v = 0; v < V; ++v) {
    if (!rim.on_rim[v] || !lines[v].valid) continue;
    snapped[v] = nearest_boundary_point(lines[v].origin, lines[v].direction, rim_direction(v), boundary, opt);
    if (snapped[v].loop < 0) {
      ++*hidden_count;
      continue;
    }
    pos->row(v) = snapped[v].point.transpose();
    (*present)[v] = 1;
    ++hits;
    ++*snapped_count;
  }
  if (opt.rim_smoothing_window > 0) smooth_rim_along_boundary(rim, reference, boundary, opt.rim_smoothing_window, &snapped, pos);
  return hits;
}

// A line's crossing with the scan, before it becomes an entry: where, on which triangle, and the angle
// between the scan's normal there and the reference vertex's normal carried over (degrees; 0 when either
// is unknown).
struct Crossing {
  Eigen::Index vertex = -1;
  Eigen::Vector3d hit = Eigen::Vector3d::Zero();
  int triangle = -1;
  double angle_deg = 0;
};

// The largest angle an entry may make with its expected normal: normal_agreement_factor × the median over
// the viseme's crossings, so it follows the scans' normal noise, and at least min_normal_angle_deg (clean
// scans have a median near 0); 180 = every crossing.
double normal_angle_limit(const std::vector<Crossing>& crossings, const NormalTransferOptions& opt) {
  if (!(opt.normal_agreement_factor > 0) || crossings.empty()) return 180;
  std::vector<double> angles;
  angles.reserve(crossings.size());
  for (const Crossing& c : crossings) angles.push_back(c.angle_deg);
  std::nth_element(angles.begin(), angles.begin() + static_cast<std::ptrdiff_t>(angles.size() / 2), angles.end());
  return std::max(opt.min_normal_angle_deg, opt.normal_agreement_factor * angles[angles.size() / 2]);
}

// Every other covered vertex (not `skip`: the rim and the lip band): its line cast into the scan, the hit
// nearest to the origin within max_hit_distance either way; refused when the scan's normal there turns
// further from the expected normal than normal_angle_limit; with onto_hit_plane, P′ moved onto the scan's
// tangent plane at the hit; a kept one then slid towards where the scan faces the expected way
// (normal_slide.h). Returns the entries; `refused` marks the crossings refused.
int cast_lines(const RayCaster& caster, const TransferViseme& vis, const std::vector<PredictedLine>& lines,
               const std::vector<std::uint8_t>& skip, const NormalTransferOptions& opt, Eigen::MatrixX3d* pos,
               std::vector<std::uint8_t>* present, std::vector<std::uint8_t>* refused, double* slide_rms_mm) {
  const float max_t = static_cast<float>(opt.max_hit_distance);
  const RowMatrixX3f normals = vertex_normals(*vis.positions, *vis.triangles);
  const RowMatrixX3f smooth = smoothed_vertex_normals(*vis.triangles, normals, opt.normal_smoothing_rings);
  std::vector<Crossing> crossings;
  for (Eigen::Index v = 0; v < static_cast<Eigen::Index>(lines.size()); ++v) {
    if (!lines[v].valid || skip[v]) continue;
    Crossing c;
    c.vertex = v;
    const float s = caster.nearest_crossing(lines[v].origin.cast<float>(), lines[v].direction.cast<float>(), max_t, &c.triangle);
    if (std::isnan(s)) continue;
    c.hit = lines[v].origin + static_cast<double>(s) * lines[v].direction;
    const Eigen::Vector3d n = normal_at_hit(c.hit, c.triangle, *vis.positions, *vis.triangles, smooth);
    if (n.squaredNorm() > 0 && lines[v].expected_normal.squaredNorm() > 0)
      c.angle_deg = std::acos(std::clamp(n.dot(lines[v].expected_normal), -1.0, 1.0)) * 180 / M_PI;
    crossings.push_back(c);
  }
  const double limit = normal_angle_limit(crossings, opt);
  const SlideSurface surface{&caster, vis.positions, vis.triangles, &smooth,
                             opt.onto_hit_plane ? &normals : nullptr};
  int hits = 0;
  double slid_sq = 0;
  for (const Crossing& c : crossings) {
    const Eigen::Vector3d& P = lines[c.vertex].origin;
    ScanPoint entry{opt.onto_hit_plane
                        ? onto_tangent_plane(P, c.hit, c.triangle, *vis.positions, *vis.triangles, normals)
                        : c.hit,
                    c.hit, c.triangle};
    if (c.angle_deg > limit) {  // unslid: its scan faces another way, so the slide has nothing to go by
      pos->row(c.vertex) = entry.point.transpose();
      (*refused)[c.vertex] = 1;  // its place stays written: the densification may take it back
      continue;
    }
    const ScanPoint slid = slide_towards_normal(entry, lines[c.vertex].expected_normal, surface, opt.slide);
    slid_sq += (slid.point - entry.point).squaredNorm();
    pos->row(c.vertex) = slid.point.transpose();
    (*present)[c.vertex] = 1;
    ++hits;
  }
  *slide_rms_mm = hits > 0 ? std::sqrt(slid_sq / hits) : 0.0;
  return hits;
}

// Viseme j's matched points (the reference's own vertices for the reference), its hit rate and rim counts.
// rim: the reference's mouth rim, or null when the rim is not followed.
void match_viseme(const std::vector<TransferViseme>& visemes, int j, int reference, const ReferenceFrame& ref,
                  const SparseTriangles& tris, const NormalTransferOptions& opt, const MouthRim* rim,
                  MatchedVisemes* matched) {
  MatchedVisemes& out = *matched;
  const RowMatrixX3f& refv = *visemes[reference].positions;
  const Eigen::Index V = refv.rows();
  Eigen::MatrixX3d& pos = out.positions[j];
  std::vector<std::uint8_t>& present = out.present[j];
  pos = Eigen::MatrixX3d::Zero(V, 3);
  present.assign(V, 0);
  out.refused[j].assign(V, 0);
  int hits = 0;
  if (j == reference) {
    for (Eigen::Index v = 0; v < V; ++v)
      if (out.coordinates[v].facet >= 0) {
        pos.row(v) = refv.row(v).cast<double>();
        present[v] = 1;
        hits += !out.inner_lip[v];
      }
  } else {
    const TransferViseme& vis = visemes[j];
    const RayCaster caster = scan_ray_caster(vis, j);  // first: it refuses a scan that is no mesh
    SparseView view;
    view.sparse = &vis.sparse;
    view.normals = sparse_vertex_normals(vis.sparse, tris);
    if (opt.blend_marker_gradients) view.gradients = marker_gradients(*ref.sparse, vis.sparse, tris, opt.gradient_ridge);
    const std::vector<PredictedLine> lines = predicted_lines(out.coordinates, ref, view, tris, opt);
    if (rim) {
      const ScanBoundary boundary = scan_boundary(*vis.positions, *vis.triangles);
      hits += snap_rim(*rim, refv, lines, boundary, opt, &pos, &present, &out.rim_snapped[j], &out.rim_hidden[j]);
    }
    std::vector<std::uint8_t> skip = out.on_rim;
    for (Eigen::Index v = 0; v < V; ++v) skip[v] = skip[v] || out.inner_lip[v];
    hits += cast_lines(caster, vis, lines, skip, opt, &pos, &present, &out.refused[j], &out.slide_rms_mm[j]);
    hits += static_cast<int>(std::count(out.refused[j].begin(), out.refused[j].end(), 1));  // they met the scan
  }
  const int counted = out.covered - out.inner_lip_count;
  out.hit_rate[j] = counted > 0 ? static_cast<double>(hits) / counted : 0.0;
}

}  // namespace

Eigen::Vector3d normal_at_hit(const Eigen::Vector3d& hit, int f, const RowMatrixX3f& positions,
                              const RowMatrixX3i& triangles, const RowMatrixX3f& normals) {
  if (f < 0 || f >= triangles.rows()) return Eigen::Vector3d::Zero();
  const auto corner = [&](int c) { return Eigen::Vector3f(positions.row(triangles(f, c)).transpose()); };
  Eigen::Vector3f w;
  closest_point_on_triangle(hit.cast<float>(), corner(0), corner(1), corner(2), &w);
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (int c = 0; c < 3; ++c) n += w[c] * normals.row(triangles(f, c)).transpose().cast<double>();
  return n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
}

Eigen::Vector3d onto_tangent_plane(const Eigen::Vector3d& p, const Eigen::Vector3d& hit, int f,
                                   const RowMatrixX3f& positions, const RowMatrixX3i& triangles,
                                   const RowMatrixX3f& normals) {
  const Eigen::Vector3d n = normal_at_hit(hit, f, positions, triangles, normals);
  if (n.squaredNorm() == 0) return p;
  return p - (p - hit).dot(n) * n;
}

RowMatrixX3f smoothed_vertex_normals(const RowMatrixX3i& triangles, const RowMatrixX3f& normals, int rings) {
  RowMatrixX3f n = normals;
  for (int round = 0; round < rings; ++round) {
    // Each vertex's normal plus its triangles' other corners' (an interior edge counts twice, from both
    // of its triangles): no neighbour lists to build, which on a 100 k-vertex scan cost more than the sums.
    RowMatrixX3f next = n;
    for (Eigen::Index f = 0; f < triangles.rows(); ++f)
      for (int c = 0; c < 3; ++c)
        next.row(triangles(f, c)) += n.row(triangles(f, (c + 1) % 3)) + n.row(triangles(f, (c + 2) % 3));
    for (Eigen::Index v = 0; v < next.rows(); ++v) {
      const float length = next.row(v).norm();
      if (length > 0) next.row(v) /= length;
    }
    n = std::move(next);
  }
  return n;
}

MatchedVisemes transfer_visemes(const std::vector<TransferViseme>& visemes, int reference,
                                const SparseTriangles& tris, const NormalTransferOptions& opt, int threads) {
  MatchedVisemes out;
  const int d = static_cast<int>(visemes.size());
  const TransferViseme& ref = visemes[reference];
  const RowMatrixX3f& refv = *ref.positions;
  const Eigen::Index V = refv.rows();
  const Eigen::MatrixX3d ref_normals = sparse_vertex_normals(ref.sparse, tris);
  out.coordinates = attach_to_sparse_mesh(refv, ref.sparse, ref_normals, tris, opt, threads);
  const bool follow_rim = opt.follow_rim && ref.triangles;  // the rim is where the reference's surface ends
  MouthRim rim = follow_rim ? mouth_rim(refv, *ref.triangles, out.coordinates, opt.min_opening_mm) : MouthRim{};
  if (!rim.loops.empty()) {
    out.mouth_width_mm = widest_span(refv, rim.loops.front());
    out.lip_band_mm = opt.lip_band_of_mouth_width * out.mouth_width_mm;
    if (out.lip_band_mm > 0) lip_band(refv, *ref.triangles, out.lip_band_mm, &rim);
  }
  out.on_rim = follow_rim ? rim.on_rim : std::vector<std::uint8_t>(V, 0);
  {
    // Vertices beyond the sparse coverage's edge: attached again, allowed to extrapolate the nearest facet
    // (the rim and the lip band always, the rest with extrapolate_uncovered; a row subset, so the covered
    // vertices are not attached twice).
    std::vector<int> uncovered;
    for (Eigen::Index v = 0; v < V; ++v) {
      const bool in_band = !rim.band_distance.empty() && std::isfinite(rim.band_distance[v]);
      if (out.coordinates[v].facet < 0 && (opt.extrapolate_uncovered || out.on_rim[v] || in_band))
        uncovered.push_back(static_cast<int>(v));
    }
    RowMatrixX3f subset(static_cast<Eigen::Index>(uncovered.size()), 3);
    for (size_t i = 0; i < uncovered.size(); ++i) subset.row(static_cast<Eigen::Index>(i)) = refv.row(uncovered[i]);
    const std::vector<std::uint8_t> all(uncovered.size(), 1);
    const auto extra = attach_to_sparse_mesh(subset, ref.sparse, ref_normals, tris, opt, threads, &all);
    for (size_t i = 0; i < uncovered.size(); ++i) out.coordinates[uncovered[i]] = extra[i];
  }
  for (const auto& c : out.coordinates) out.covered += c.facet >= 0, out.extrapolated += c.extrapolated;
  out.inner_lip.assign(V, 0);
  if (!rim.band_distance.empty())
    for (Eigen::Index v = 0; v < V; ++v)
      if (!out.on_rim[v] && out.coordinates[v].facet >= 0 && std::isfinite(rim.band_distance[v]))
        out.inner_lip[v] = 1, ++out.inner_lip_count;
  out.rim_snapped.assign(d, 0);
  out.rim_hidden.assign(d, 0);
  out.slide_rms_mm.assign(d, 0.0);
  out.refused.resize(d);
  out.positions.resize(d);
  out.present.resize(d);
  out.hit_rate.assign(d, 0.0);
  // Visemes are independent (each writes only its own outputs), so the result does not depend on timing; an
  // error in one (a scan the ray caster refuses) reaches the caller as itself.
  const ReferenceFrame frame = reference_frame(ref, tris, opt);
  parallel_for(d, threads,
               [&](int j) { match_viseme(visemes, j, reference, frame, tris, opt, follow_rim ? &rim : nullptr, &out); });
  return out;
}

}  // namespace dh
