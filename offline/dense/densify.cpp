// Densification, paper §4.1 eq. 3 (see densify.h).
#include "dense/densify.h"

#include <Eigen/Geometry>
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <map>
#include <queue>

#include "common/error.h"

namespace dh {
namespace {

// Per-vertex least squares for mean + modes given β; fills result.mean/modes for solved vertices.
// Returns the RMS residual over present entries.
double solve_vertices(const MatchedVisemes& m, const Eigen::MatrixXd& beta, const std::vector<std::uint8_t>& solved,
                      double ridge, Eigen::MatrixX3d* mean, Eigen::MatrixXd* modes) {
  const int d = static_cast<int>(beta.rows()), q = static_cast<int>(beta.cols());
  const Eigen::Index V = static_cast<Eigen::Index>(solved.size());
  Eigen::MatrixXd G(d, q + 1);
  G.col(0).setOnes();
  G.rightCols(q) = beta;
  // Most vertices are present in the same visemes: factor each distinct pattern once.
  std::map<std::uint64_t, Eigen::LDLT<Eigen::MatrixXd>> cache;
  double sum = 0;
  long count = 0;
  for (Eigen::Index v = 0; v < V; ++v) {
    if (!solved[v]) continue;
    std::uint64_t mask = 0;
    for (int i = 0; i < d; ++i)
      if (m.present[i][v]) mask |= std::uint64_t{1} << i;
    auto it = cache.find(mask);
    if (it == cache.end()) {
      Eigen::MatrixXd Gp(0, q + 1);
      std::vector<int> rows;
      for (int i = 0; i < d; ++i)
        if (mask >> i & 1) rows.push_back(i);
      Gp.resize(static_cast<Eigen::Index>(rows.size()), q + 1);
      for (size_t r = 0; r < rows.size(); ++r) Gp.row(r) = G.row(rows[r]);
      Eigen::MatrixXd N = Gp.transpose() * Gp;
      const double tr = N.trace() / (q + 1);
      for (int k = 1; k <= q; ++k) N(k, k) += ridge * tr;
      it = cache.emplace(mask, Eigen::LDLT<Eigen::MatrixXd>(N)).first;
    }
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(q + 1, 3);
    for (int i = 0; i < d; ++i)
      if (mask >> i & 1) rhs += G.row(i).transpose() * m.positions[i].row(v);
    const Eigen::MatrixXd theta = it->second.solve(rhs);  // (q+1) × 3
    mean->row(v) = theta.row(0);
    for (int k = 0; k < q; ++k) modes->block<3, 1>(3 * v, k) = theta.row(1 + k).transpose();
    for (int i = 0; i < d; ++i)
      if (mask >> i & 1) {
        sum += (m.positions[i].row(v) - G.row(i) * theta).squaredNorm();
        count += 3;
      }
  }
  return count ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
}

// β_i from the current dense model: min Σ_v present ‖x_i(v) − mean(v) − U_v β‖² (q × q).
void refine_beta(const MatchedVisemes& m, const std::vector<std::uint8_t>& solved, const Eigen::MatrixX3d& mean,
                 const Eigen::MatrixXd& modes, Eigen::MatrixXd* beta) {
  const int d = static_cast<int>(beta->rows()), q = static_cast<int>(beta->cols());
  for (int i = 0; i < d; ++i) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(q, q);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(q);
    for (Eigen::Index v = 0; v < mean.rows(); ++v) {
      if (!solved[v] || !m.present[i][v]) continue;
      const Eigen::MatrixXd U = modes.middleRows(3 * v, 3);
      A += U.transpose() * U;
      b += U.transpose() * (m.positions[i].row(v) - mean.row(v)).transpose();
    }
    const Eigen::VectorXd x = A.ldlt().solve(b);
    if (x.allFinite()) beta->row(i) = x.transpose();
  }
}

}  // namespace

DensifyResult densify(const MatchedVisemes& m, const Eigen::MatrixXd& alpha, const RowMatrixX3f& reference,
                      const RowMatrixX3i& triangles, const DensifyOptions& opt) {
  const int d = static_cast<int>(alpha.rows()), q = static_cast<int>(alpha.cols());
  const Eigen::Index V = reference.rows();
  if (static_cast<int>(m.present.size()) != d) throw Error("densify: viseme count and α rows differ");
  if (d > 64) throw Error("densify: at most 64 visemes");
  if (d < q + 1)
    throw Error("densify: " + std::to_string(d) + " visemes cannot determine a mean and " + std::to_string(q) +
                " modes (need at least " + std::to_string(q + 1) + ")");
  const int min_visemes = opt.min_visemes > 0 ? opt.min_visemes : std::min(d, q + 2);
  DensifyResult r;
  r.viseme_count.assign(V, 0);
  r.solved.assign(V, 0);
  for (Eigen::Index v = 0; v < V; ++v) {
    for (int i = 0; i < d; ++i) r.viseme_count[v] += m.present[i][v];
    r.solved[v] = r.viseme_count[v] >= min_visemes;
    r.solved_count += r.solved[v];
  }
  r.mean = reference.cast<double>();
  r.modes = Eigen::MatrixXd::Zero(3 * V, q);
  r.beta = alpha;
  r.residual_history.push_back(solve_vertices(m, r.beta, r.solved, opt.ridge, &r.mean, &r.modes));
  if (opt.refinement_iterations > 0) {
    for (int it = 0; it < opt.refinement_iterations; ++it) {
      refine_beta(m, r.solved, r.mean, r.modes, &r.beta);
      r.residual_history.push_back(solve_vertices(m, r.beta, r.solved, opt.ridge, &r.mean, &r.modes));
    }
  }

  // Fall-off outside the solved region: surface distance (Dijkstra along edges) to the nearest solved
  // vertex, its displacement copied and smoothed over the band, scaled by a smoothstep of the distance.
  std::vector<std::vector<std::pair<int, double>>> adj(V);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int e = 0; e < 3; ++e) {
      const int a = triangles(f, e), b = triangles(f, (e + 1) % 3);
      const double len = (reference.row(a) - reference.row(b)).cast<double>().norm();
      adj[a].emplace_back(b, len);
      adj[b].emplace_back(a, len);
    }
  std::vector<double> dist(V, std::numeric_limits<double>::infinity());
  std::vector<int> source(V, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  for (Eigen::Index v = 0; v < V; ++v)
    if (r.solved[v]) dist[v] = 0, source[v] = static_cast<int>(v), heap.emplace(0.0, static_cast<int>(v));
  while (!heap.empty()) {
    const auto [dv, v] = heap.top();
    heap.pop();
    if (dv > dist[v] || dv > opt.falloff_width) continue;
    for (const auto& [u, len] : adj[v])
      if (dv + len < dist[u] || (dv + len == dist[u] && source[v] < source[u])) {
        dist[u] = dv + len;
        source[u] = source[v];
        heap.emplace(dist[u], u);
      }
  }
  const int cols = 3 + 3 * q;  // displacement of the mean + the mode vectors, per vertex
  Eigen::MatrixXd disp = Eigen::MatrixXd::Zero(V, cols);
  auto pack = [&](Eigen::Index v) {
    Eigen::VectorXd x(cols);
    x.head<3>() = (r.mean.row(v) - reference.row(v).cast<double>()).transpose();
    for (int k = 0; k < q; ++k) x.segment<3>(3 + 3 * k) = r.modes.block<3, 1>(3 * v, k);
    return x;
  };
  std::vector<std::uint8_t> band(V, 0);
  for (Eigen::Index v = 0; v < V; ++v) {
    if (r.solved[v]) {
      disp.row(v) = pack(v).transpose();
    } else if (source[v] >= 0 && dist[v] < opt.falloff_width) {
      disp.row(v) = pack(source[v]).transpose();
      band[v] = 1;
    }
  }
  for (int it = 0; it < opt.smoothing_iterations; ++it) {
    Eigen::MatrixXd next = disp;
    for (Eigen::Index v = 0; v < V; ++v) {
      if (!band[v] || adj[v].empty()) continue;
      Eigen::RowVectorXd acc = Eigen::RowVectorXd::Zero(cols);
      for (const auto& nb : adj[v]) acc += disp.row(nb.first);
      next.row(v) = acc / static_cast<double>(adj[v].size());
    }
    disp.swap(next);
  }
  r.weight = Eigen::VectorXd::Zero(V);
  for (Eigen::Index v = 0; v < V; ++v) {
    if (r.solved[v]) {
      r.weight[v] = 1;
      continue;
    }
    if (!band[v]) {
      r.mean.row(v) = reference.row(v).cast<double>();
      r.modes.middleRows(3 * v, 3).setZero();
      continue;
    }
    const double s = std::clamp(1 - dist[v] / opt.falloff_width, 0.0, 1.0);
    const double w = s * s * (3 - 2 * s);  // smoothstep: zero slope at both ends of the band
    r.weight[v] = w;
    r.mean.row(v) = reference.row(v).cast<double>() + w * disp.block<1, 3>(v, 0);
    for (int k = 0; k < q; ++k) r.modes.block<3, 1>(3 * v, k) = w * disp.block<1, 3>(v, 3 + 3 * k).transpose();
  }
  return r;
}

Eigen::MatrixX3d dense_shape(const DensifyResult& model, const Eigen::VectorXd& alpha) {
  const Eigen::VectorXd flat = model.modes * alpha;
  Eigen::MatrixX3d x = model.mean;
  for (Eigen::Index v = 0; v < x.rows(); ++v) x.row(v) += flat.segment<3>(3 * v).transpose();
  return x;
}

}  // namespace dh
