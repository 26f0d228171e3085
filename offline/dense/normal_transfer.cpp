// Affine normal transfer (paper §4.2, Fig. 3; see normal_transfer.h).
#include "dense/normal_transfer.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <memory>
#include <nanoflann.hpp>
#include <thread>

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

Eigen::Vector3d residual(const Eigen::Vector3d& M, const Eigen::Matrix3d& P, const Eigen::Matrix3d& N,
                         const Eigen::Vector3d& x) {
  const Eigen::Vector3d w(x[0], x[1], 1 - x[0] - x[1]);
  return P * w + x[2] * (N * w) - M;
}

}  // namespace

bool solve_facet_coordinates(const Eigen::Vector3d& M, const Eigen::Matrix3d& P, const Eigen::Matrix3d& N,
                             int iterations, double* alpha, double* beta, double* t) {
  const Eigen::Vector3d e1 = P.col(0) - P.col(2), e2 = P.col(1) - P.col(2);
  const Eigen::Vector3d n1 = N.col(0) - N.col(2), n2 = N.col(1) - N.col(2);
  const double scale = std::max({e1.norm(), e2.norm(), 1e-9});
  const double tol = 1e-9 * scale + 1e-12 * M.norm();
  // Starts: the orthogonal projection of M on the facet plane (exact when the normals are all equal),
  // the centroid, and points near each corner.
  std::vector<Eigen::Vector3d> starts;
  {
    const Eigen::Vector3d fn = e1.cross(e2);
    Eigen::Matrix3d A;
    A << e1, e2, fn;
    const Eigen::Vector3d x = A.partialPivLu().solve(M - P.col(2));
    Eigen::Vector3d blended = N * Eigen::Vector3d(x[0], x[1], 1 - x[0] - x[1]);
    const double denom = blended.dot(fn.normalized());
    const double t0 = std::abs(denom) > 1e-9 ? x[2] * fn.norm() / denom : 0.0;
    if (x.allFinite()) starts.emplace_back(x[0], x[1], t0);
  }
  starts.emplace_back(1.0 / 3, 1.0 / 3, 0.0);
  starts.emplace_back(0.8, 0.1, 0.0);
  starts.emplace_back(0.1, 0.8, 0.0);
  starts.emplace_back(0.1, 0.1, 0.0);
  for (const Eigen::Vector3d& x0 : starts) {
    Eigen::Vector3d x = x0;
    Eigen::Vector3d F = residual(M, P, N, x);
    double f = F.squaredNorm();
    for (int it = 0; it < iterations && std::sqrt(f) > tol; ++it) {
      const Eigen::Vector3d w(x[0], x[1], 1 - x[0] - x[1]);
      Eigen::Matrix3d J;
      J.col(0) = e1 + x[2] * n1;
      J.col(1) = e2 + x[2] * n2;
      J.col(2) = N * w;
      const Eigen::Vector3d dx = J.partialPivLu().solve(-F);
      if (!dx.allFinite()) break;
      // Backtracking: halve the step until ‖F‖² decreases.
      double step = 1;
      bool improved = false;
      for (int ls = 0; ls < 30; ++ls, step *= 0.5) {
        const Eigen::Vector3d xn = x + step * dx;
        const Eigen::Vector3d Fn = residual(M, P, N, xn);
        if (Fn.squaredNorm() < f) {
          x = xn, F = Fn, f = Fn.squaredNorm();
          improved = true;
          break;
        }
      }
      if (!improved) break;
    }
    if (std::sqrt(f) <= tol * 10 + 1e-7) {
      *alpha = x[0], *beta = x[1], *t = x[2];
      return true;
    }
  }
  return false;
}

std::vector<FacetCoordinates> attach_to_sparse_mesh(const RowMatrixX3f& vertices, const Eigen::MatrixX3d& sparse,
                                                    const Eigen::MatrixX3d& sparse_normals,
                                                    const SparseTriangles& tris, const NormalTransferOptions& opt) {
  const int nf = static_cast<int>(tris.rows());
  PointCloud cloud;
  for (int f = 0; f < nf; ++f)
    cloud.pts.push_back((sparse.row(tris(f, 0)) + sparse.row(tris(f, 1)) + sparse.row(tris(f, 2))).transpose() / 3);
  std::vector<FacetCoordinates> out(vertices.rows());
  if (nf == 0) return out;
  KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(8));
  tree.buildIndex();
  const size_t k = std::min<size_t>(opt.candidate_facets, nf);
  auto work = [&](Eigen::Index begin, Eigen::Index end) {
    std::vector<std::uint32_t> idx(k);
    std::vector<double> d2(k);
    for (Eigen::Index v = begin; v < end; ++v) {
      const Eigen::Vector3d M = vertices.row(v).cast<double>().transpose();
      const size_t found = tree.knnSearch(M.data(), k, idx.data(), d2.data());
      FacetCoordinates best;
      best.distance = std::numeric_limits<double>::infinity();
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
        if (a < -opt.inside_tolerance || b < -opt.inside_tolerance || g < -opt.inside_tolerance) continue;
        const Eigen::Vector3d H = P * Eigen::Vector3d(a, b, g);
        const double dist = (M - H).norm();
        if (dist < best.distance || (dist == best.distance && f < best.facet)) best = {f, a, b, t, dist};
      }
      if (best.facet >= 0 && best.distance <= opt.max_attach_distance) out[v] = best;
    }
  };
  // Two halves in parallel: each vertex is independent, so the result does not depend on the split.
  const Eigen::Index n = vertices.rows(), half = n / 2;
  std::thread other(work, half, n);
  work(0, half);
  other.join();
  return out;
}

MatchedVisemes transfer_visemes(const std::vector<TransferViseme>& visemes, int reference,
                                const SparseTriangles& tris, const NormalTransferOptions& opt, int threads) {
  MatchedVisemes out;
  const int d = static_cast<int>(visemes.size());
  const TransferViseme& ref = visemes[reference];
  const RowMatrixX3f& refv = *ref.positions;
  const Eigen::Index V = refv.rows();
  out.coordinates = attach_to_sparse_mesh(refv, ref.sparse, sparse_vertex_normals(ref.sparse, tris), tris, opt);
  for (const auto& c : out.coordinates) out.covered += c.facet >= 0;
  out.positions.resize(d);
  out.present.resize(d);
  out.hit_rate.assign(d, 0.0);
  auto one = [&](int j) {
    Eigen::MatrixX3d& pos = out.positions[j];
    std::vector<std::uint8_t>& present = out.present[j];
    pos = Eigen::MatrixX3d::Zero(V, 3);
    present.assign(V, 0);
    int hits = 0;
    if (j == reference) {
      for (Eigen::Index v = 0; v < V; ++v)
        if (out.coordinates[v].facet >= 0) {
          pos.row(v) = refv.row(v).cast<double>();
          present[v] = 1;
          ++hits;
        }
    } else {
      const TransferViseme& vis = visemes[j];
      const Eigen::MatrixX3d normals = sparse_vertex_normals(vis.sparse, tris);
      const RayCaster caster(*vis.positions, *vis.triangles);
      const float max_t = static_cast<float>(opt.max_hit_distance);
      for (Eigen::Index v = 0; v < V; ++v) {
        const FacetCoordinates& c = out.coordinates[v];
        if (c.facet < 0) continue;
        const Eigen::Vector3d w(c.alpha, c.beta, 1 - c.alpha - c.beta);
        Eigen::Vector3d H = Eigen::Vector3d::Zero(), N = Eigen::Vector3d::Zero();
        for (int k = 0; k < 3; ++k) {
          H += w[k] * vis.sparse.row(tris(c.facet, k)).transpose();
          N += w[k] * normals.row(tris(c.facet, k)).transpose();
        }
        if (N.norm() < 1e-12) continue;
        // Search from the point the reference offset predicts, P′ = H′ + t·N′ (t from the reference, N′
        // blended like N there): where the skin lies off the sparse facet (lips, nose), the nearest
        // crossing to H′ can be another sheet of skin; the one nearest to P′ is the same sheet.
        const Eigen::Vector3d P = H + (opt.search_from_prediction ? c.offset : 0.0) * N;
        N.normalize();
        const Eigen::Vector3f o = P.cast<float>(), dir = N.cast<float>();
        const float tp = caster.intersect(o, dir, max_t);
        const float tn = caster.intersect(o, -dir, max_t);
        if (!std::isfinite(tp) && !std::isfinite(tn)) continue;
        const double s = tp <= tn ? static_cast<double>(tp) : -static_cast<double>(tn);
        H = P;
        pos.row(v) = (H + s * N).transpose();
        present[v] = 1;
        ++hits;
      }
    }
    out.hit_rate[j] = out.covered > 0 ? static_cast<double>(hits) / out.covered : 0.0;
  };
  // Visemes are independent: a fixed round-robin split, so the result does not depend on timing.
  threads = std::max(1, std::min(threads, d));
  std::vector<std::thread> pool;
  for (int w = 1; w < threads; ++w)
    pool.emplace_back([&, w] {
      for (int j = w; j < d; j += threads) one(j);
    });
  for (int j = 0; j < d; j += threads) one(j);
  for (auto& th : pool) th.join();
  return out;
}

}  // namespace dh
