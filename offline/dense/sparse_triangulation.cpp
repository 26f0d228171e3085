// Sparse triangulation (see sparse_triangulation.h).
#include "dense/sparse_triangulation.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <set>

#include "common/error.h"
#include "common/mesh_normals.h"

namespace dh {

SparseTriangles delaunay_2d(const Eigen::MatrixX2d& in) {
  const int n = static_cast<int>(in.rows());
  if (n < 3) return SparseTriangles(0, 3);
  // Bowyer–Watson with a super triangle; O(n²), fine for a few hundred markers. Points are centred and
  // scaled to unit size first so the in-circle tests are well conditioned.
  const Eigen::RowVector2d c = in.colwise().mean();
  const double scale = std::max(1e-12, (in.rowwise() - c).cwiseAbs().maxCoeff());
  std::vector<Eigen::Vector2d> p(n + 3);
  for (int i = 0; i < n; ++i) p[i] = ((in.row(i) - c) / scale).transpose();
  p[n] = {-100, -100};
  p[n + 1] = {100, -100};
  p[n + 2] = {0, 100};
  struct Tri {
    std::array<int, 3> v;
    Eigen::Vector2d cc;
    double r2;
  };
  auto make = [&](int a, int b, int d) {
    const Eigen::Vector2d A = p[a], B = p[b], C = p[d];
    const double det = (B - A).x() * (C - A).y() - (B - A).y() * (C - A).x();
    if (det < 0) std::swap(b, d);
    const Eigen::Vector2d a2 = p[a], b2 = p[b], c2 = p[d];
    const double dd = 2 * (a2.x() * (b2.y() - c2.y()) + b2.x() * (c2.y() - a2.y()) + c2.x() * (a2.y() - b2.y()));
    Eigen::Vector2d cc;
    if (std::abs(dd) < 1e-300) {
      cc = (a2 + b2 + c2) / 3;
    } else {
      cc.x() = (a2.squaredNorm() * (b2.y() - c2.y()) + b2.squaredNorm() * (c2.y() - a2.y()) +
                c2.squaredNorm() * (a2.y() - b2.y())) / dd;
      cc.y() = (a2.squaredNorm() * (c2.x() - b2.x()) + b2.squaredNorm() * (a2.x() - c2.x()) +
                c2.squaredNorm() * (b2.x() - a2.x())) / dd;
    }
    return Tri{{a, b, d}, cc, (a2 - cc).squaredNorm()};
  };
  std::vector<Tri> tris{make(n, n + 1, n + 2)};
  for (int i = 0; i < n; ++i) {
    std::vector<Tri> keep;
    std::map<std::pair<int, int>, int> edge_count;
    std::vector<std::pair<int, int>> edge_order;
    keep.reserve(tris.size() + 2);
    for (const Tri& t : tris) {
      if ((p[i] - t.cc).squaredNorm() < t.r2 * (1 + 1e-12)) {
        for (int e = 0; e < 3; ++e) {
          const std::pair<int, int> key{std::min(t.v[e], t.v[(e + 1) % 3]), std::max(t.v[e], t.v[(e + 1) % 3])};
          if (edge_count[key]++ == 0) edge_order.push_back(key);
        }
      } else {
        keep.push_back(t);
      }
    }
    for (const auto& e : edge_order)
      if (edge_count[e] == 1) keep.push_back(make(e.first, e.second, i));
    tris.swap(keep);
  }
  std::vector<std::array<int, 3>> out;
  for (const Tri& t : tris)
    if (t.v[0] < n && t.v[1] < n && t.v[2] < n) out.push_back(t.v);
  std::sort(out.begin(), out.end());  // deterministic order
  SparseTriangles f(static_cast<int>(out.size()), 3);
  for (size_t i = 0; i < out.size(); ++i) f.row(i) << out[i][0], out[i][1], out[i][2];
  return f;
}

Eigen::MatrixX3d sparse_vertex_normals(const Eigen::MatrixX3d& x, const SparseTriangles& f) {
  return vertex_normals(x, f);
}

namespace {

// The markers to triangulate: all but the excluded ones.
std::vector<int> used_markers(int n, const std::vector<int>& excluded_markers) {
  const std::set<int> excluded(excluded_markers.begin(), excluded_markers.end());
  std::vector<int> used;
  for (int i = 0; i < n; ++i)
    if (!excluded.count(i)) used.push_back(i);
  if (used.size() < 3) throw Error("sparse triangulation: fewer than 3 markers to triangulate");
  return used;
}

// The frontal frame of a marker cloud x (centred: xc): right and up span the projection plane, axis points
// out of the face; (right, up, axis) right-handed.
struct FrontalFrame {
  Eigen::Vector3d right, up, axis;
};

FrontalFrame frontal_frame(const Eigen::MatrixX3d& xc) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(xc.transpose() * xc);
  // Smallest principal axis = depth. It points out of the face where the centre of the marker cloud
  // (nose, lips) stands in front of its rim (cheeks, jaw line).
  Eigen::Vector3d axis = eig.eigenvectors().col(0);
  const Eigen::Vector3d u = eig.eigenvectors().col(2), v = eig.eigenvectors().col(1);
  Eigen::VectorXd depth = xc * axis, radial(xc.rows());
  for (int i = 0; i < xc.rows(); ++i) radial[i] = std::hypot(xc.row(i).dot(u), xc.row(i).dot(v));
  std::vector<double> r(radial.data(), radial.data() + radial.size());
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  const double median_r = r[r.size() / 2];
  double inner = 0, outer = 0;
  int ni = 0, no = 0;
  for (int i = 0; i < xc.rows(); ++i) {
    if (radial[i] < median_r)
      inner += depth[i], ++ni;
    else
      outer += depth[i], ++no;
  }
  if (ni > 0 && no > 0 && inner / ni < outer / no) axis = -axis;
  return {u, axis.cross(u), axis};
}

// The Delaunay edges (into result.edges, in first-seen order) with their length and their change over the
// modes (first order, ±1σ, as a fraction of the length: result.edge_strain). Returns the lengths.
std::vector<double> measure_edges(const SparseModel& model, const Eigen::MatrixX3d& mean,
                                  const std::vector<int>& used, const SparseTriangles& local,
                                  std::map<std::pair<int, int>, int>& edge_id,
                                  SparseTriangulationResult& result) {
  for (int t = 0; t < local.rows(); ++t)
    for (int e = 0; e < 3; ++e) {
      const int a = used[local(t, e)], b = used[local(t, (e + 1) % 3)];
      const std::pair<int, int> key{std::min(a, b), std::max(a, b)};
      if (!edge_id.count(key)) {
        edge_id[key] = static_cast<int>(result.edges.size());
        result.edges.push_back(key);
      }
    }
  std::vector<double> length(result.edges.size());
  for (size_t e = 0; e < result.edges.size(); ++e) {
    const auto [a, b] = result.edges[e];
    const Eigen::Vector3d d = mean.row(a) - mean.row(b);
    length[e] = d.norm();
    const Eigen::Vector3d dir = d / std::max(1e-12, d.norm());
    double var = 0;
    for (int k = 0; k < model.mode_count(); ++k) {
      const Eigen::Vector3d dk = model.sigma[k] * (model.modes.block<3, 1>(3 * a, k) - model.modes.block<3, 1>(3 * b, k));
      var += std::pow(dir.dot(dk), 2);
    }
    result.edge_strain.push_back(std::sqrt(var) / std::max(1e-9, length[e]));
  }
  return length;
}

using Triangle = std::array<int, 3>;

// Mouth: drops the triangles with a lip-gap edge (strain above the threshold).
void remove_mouth(std::vector<Triangle>& tris, const std::function<int(int, int)>& eid, double threshold,
                  SparseTriangulationResult& result) {
  std::set<int> mouth;
  for (size_t e = 0; e < result.edges.size(); ++e)
    if (result.edge_strain[e] > threshold) mouth.insert(static_cast<int>(e));
  std::vector<Triangle> keep;
  for (const auto& t : tris) {
    bool gap = false;
    for (int e = 0; e < 3; ++e) gap |= mouth.count(eid(t[e], t[(e + 1) % 3])) > 0;
    if (gap)
      ++result.removed_mouth;
    else
      keep.push_back(t);
  }
  tris.swap(keep);
  for (int e : mouth) result.mouth_edges.push_back(result.edges[e]);
}

// Border: peels hull triangles whose boundary edge is longer than max_length, until none is.
void peel_border(std::vector<Triangle>& tris, const std::function<int(int, int)>& eid,
                 const std::vector<double>& length, double max_length, SparseTriangulationResult& result) {
  for (bool changed = true; changed;) {
    changed = false;
    std::map<int, int> uses;
    for (const auto& t : tris)
      for (int e = 0; e < 3; ++e) ++uses[eid(t[e], t[(e + 1) % 3])];
    std::vector<Triangle> keep;
    for (const auto& t : tris) {
      bool drop = false;
      for (int e = 0; e < 3; ++e) {
        const int id = eid(t[e], t[(e + 1) % 3]);
        if (uses[id] == 1 && length[id] > max_length) drop = true;
      }
      if (drop) {
        ++result.removed_border;
        changed = true;
      } else {
        keep.push_back(t);
      }
    }
    tris.swap(keep);
  }
}

}  // namespace

SparseTriangulationResult triangulate_sparse_model(const SparseModel& model,
                                                   const SparseTriangulationOptions& options) {
  SparseTriangulationResult result;
  const Eigen::MatrixX3d mean = model.shape(Eigen::VectorXd::Zero(model.mode_count()));
  const std::vector<int> used = used_markers(model.marker_count(), options.excluded_markers);
  Eigen::MatrixX3d x(used.size(), 3);
  for (size_t i = 0; i < used.size(); ++i) x.row(i) = mean.row(used[i]);
  const Eigen::RowVector3d centroid = x.colwise().mean();
  const Eigen::MatrixX3d xc = x.rowwise() - centroid;
  const FrontalFrame frame = frontal_frame(xc);
  result.frontal_axis = frame.axis;
  Eigen::MatrixX2d proj(x.rows(), 2);
  for (int i = 0; i < x.rows(); ++i) proj.row(i) << xc.row(i).dot(frame.right), xc.row(i).dot(frame.up);
  const SparseTriangles local = delaunay_2d(proj);  // CCW in (right, up) = CCW seen from the front

  std::map<std::pair<int, int>, int> edge_id;
  const std::vector<double> length = measure_edges(model, mean, used, local, edge_id, result);
  std::vector<double> sorted = length;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median_length = sorted.empty() ? 0 : sorted[sorted.size() / 2];

  std::vector<Triangle> tris;
  for (int t = 0; t < local.rows(); ++t)
    tris.push_back({used[local(t, 0)], used[local(t, 1)], used[local(t, 2)]});
  const auto eid = [&](int a, int b) { return edge_id.at({std::min(a, b), std::max(a, b)}); };
  remove_mouth(tris, eid, options.mouth_strain_threshold, result);
  peel_border(tris, eid, length, options.max_edge_factor * median_length, result);
  result.triangles.resize(static_cast<int>(tris.size()), 3);
  for (size_t t = 0; t < tris.size(); ++t) result.triangles.row(t) << tris[t][0], tris[t][1], tris[t][2];
  return result;
}

}  // namespace dh
