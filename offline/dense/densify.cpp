// Densification, paper §4.1 eq. 3 (see densify.h).
#include "dense/densify.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "common/dense_decompositions.h"
#include "common/error.h"
#include "common/harmonic_extension.h"
#include "common/linear_shape.h"
#include "common/mesh_adjacency.h"
#include "dense/unfold.h"

namespace dh {
namespace {

using Presence = std::vector<std::vector<std::uint8_t>>;  // d × V
using Neighbours = std::vector<std::vector<int>>;  // V: the reference mesh's edge graph (mesh_adjacency.h)

std::uint64_t mask_of(const Presence& present, Eigen::Index v) {
  std::uint64_t mask = 0;
  for (size_t i = 0; i < present.size(); ++i)
    if (present[i][v]) mask |= std::uint64_t{1} << i;
  return mask;
}

// The (q+1) × (q+1) normal matrix of the design G = [1 β] restricted to one presence pattern, factored
// once per pattern (most vertices share a few patterns), and its inverse for the leverages h_ii.
struct PatternSystem {
  Eigen::LDLT<Eigen::MatrixXd> ldlt;
  Eigen::MatrixXd inverse;
  double rcond = 0;  // smallest / largest eigenvalue of the normal matrix in β units of one std per mode
};

class PatternSolver {
 public:
  // weights: d per-viseme weights (empty = 1).
  PatternSolver(const Eigen::MatrixXd& beta, const std::vector<double>& weights, double ridge,
                const Eigen::MatrixXd* prior = nullptr, double prior_weight = 0)
      : ridge_(ridge), prior_(prior && prior->size() ? prior : nullptr), prior_weight_(prior_weight) {
    const int d = static_cast<int>(beta.rows()), q = static_cast<int>(beta.cols());
    G_.resize(d, q + 1);
    G_.col(0).setOnes();
    G_.rightCols(q) = beta;
    w_ = weights.empty() ? std::vector<double>(d, 1.0) : weights;
    scale_ = Eigen::VectorXd::Ones(q + 1);
    for (int k = 0; k < q; ++k) {
      const Eigen::VectorXd b = beta.col(k);
      const double sd = std::sqrt((b.array() - b.mean()).square().sum() / std::max(1, d - 1));
      scale_[k + 1] = sd > 0 ? sd : 1.0;
    }
  }
  const Eigen::MatrixXd& design() const { return G_; }
  double weight(int i) const { return w_[i]; }
  const PatternSystem& system(std::uint64_t mask) {
    auto it = cache_.find(mask);
    if (it != cache_.end()) return it->second;
    const Eigen::Index p = G_.cols();
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(p, p);
    for (Eigen::Index i = 0; i < G_.rows(); ++i)
      if (mask >> i & 1) N += w_[i] * G_.row(i).transpose() * G_.row(i);
    PatternSystem sys;
    {
      const Eigen::MatrixXd Ns = scale_.asDiagonal() * N * scale_.asDiagonal();
      const Eigen::VectorXd ev = symmetric_eigen(Ns, /*with_vectors=*/false).values;
      sys.rcond = ev[ev.size() - 1] > 0 ? std::max(0.0, ev[0]) / ev[ev.size() - 1] : 0.0;
    }
    const double tr = N.trace() / static_cast<double>(p);
    for (Eigen::Index k = 1; k < p; ++k) N(k, k) += ridge_ * tr;
    if (prior_)
      for (Eigen::Index k = 1; k < p; ++k) N(k, k) += prior_weight_ * scale_[k] * scale_[k];
    sys.ldlt.compute(N);
    sys.inverse = sys.ldlt.solve(Eigen::MatrixXd::Identity(p, p));
    return cache_.emplace(mask, std::move(sys)).first->second;
  }
  // θ ((q+1) × 3) of vertex v over the visemes in `mask`.
  Eigen::MatrixXd solve(const MatchedVisemes& m, Eigen::Index v, std::uint64_t mask) {
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(G_.cols(), 3);
    for (Eigen::Index i = 0; i < G_.rows(); ++i)
      if (mask >> i & 1) rhs += w_[i] * G_.row(i).transpose() * m.positions[i].row(v);
    if (prior_)
      for (Eigen::Index k = 1; k < G_.cols(); ++k)
        rhs.row(k) += prior_weight_ * scale_[k] * scale_[k] * prior_->block<3, 1>(3 * v, k - 1).transpose();
    return system(mask).ldlt.solve(rhs);
  }
  // Deleted residual of entry i (mm): ‖x_i − g_i θ‖ / (1 − h_ii), the error of the fit without entry i.
  double deleted_residual(const MatchedVisemes& m, Eigen::Index v, std::uint64_t mask, const Eigen::MatrixXd& theta,
                          int i) {
    const double h = w_[i] * G_.row(i) * system(mask).inverse * G_.row(i).transpose();
    const double r = (m.positions[i].row(v) - G_.row(i) * theta).norm();
    return r / std::max(1e-2, 1.0 - h);
  }

 private:
  Eigen::MatrixXd G_;
  std::vector<double> w_;
  Eigen::VectorXd scale_;
  double ridge_;
  const Eigen::MatrixXd* prior_;
  double prior_weight_;
  std::map<std::uint64_t, PatternSystem> cache_;
};

// The pattern solvers of the final solve: the prior at its full weight on the skin, at `rim_prior_weight`
// on the mouth rim, at `inner_lip_prior_weight` on the inner lip where it has entries (DensifyOptions).
class VertexSolvers {
 public:
  VertexSolvers(const MatchedVisemes& m, const Eigen::MatrixXd& beta, const DensifyOptions& opt)
      : on_rim_(m.on_rim), inner_lip_(m.inner_lip),
        skin_(beta, opt.viseme_weights, opt.ridge, &opt.prior_modes, opt.prior_weight),
        rim_(beta, opt.viseme_weights, opt.ridge, &opt.prior_modes, opt.rim_prior_weight),
        lip_(beta, opt.viseme_weights, opt.ridge, &opt.prior_modes, opt.inner_lip_prior_weight) {}
  const Eigen::MatrixXd& design() const { return skin_.design(); }
  PatternSolver& of(Eigen::Index v) {
    if (static_cast<size_t>(v) < inner_lip_.size() && inner_lip_[v]) return lip_;
    return static_cast<size_t>(v) < on_rim_.size() && on_rim_[v] ? rim_ : skin_;
  }

 private:
  const std::vector<std::uint8_t>& on_rim_;
  const std::vector<std::uint8_t>& inner_lip_;
  PatternSolver skin_, rim_, lip_;
};

// Per-vertex least squares for mean + modes given β over the entries in `present`; fills mean/modes for
// solved vertices. Returns the RMS residual over present entries.
double solve_vertices(const MatchedVisemes& m, const Presence& present, const Eigen::MatrixXd& beta,
                      const DensifyOptions& opt, const std::vector<std::uint8_t>& solved, Eigen::MatrixX3d* mean,
                      Eigen::MatrixXd* modes) {
  const int d = static_cast<int>(beta.rows()), q = static_cast<int>(beta.cols());
  VertexSolvers solvers(m, beta, opt);
  const Eigen::MatrixXd& G = solvers.design();
  double sum = 0;
  long count = 0;
  for (Eigen::Index v = 0; v < static_cast<Eigen::Index>(solved.size()); ++v) {
    if (!solved[v]) continue;
    const std::uint64_t mask = mask_of(present, v);
    const Eigen::MatrixXd theta = solvers.of(v).solve(m, v, mask);  // (q+1) × 3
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

// A mouth-rim vertex's entries are not judged by the outlier tests (DensifyOptions::test_rim_entries).
bool exempt(const MatchedVisemes& m, const DensifyOptions& opt, Eigen::Index v) {
  return !opt.test_rim_entries && static_cast<size_t>(v) < m.on_rim.size() && m.on_rim[v];
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// Test 1 (densify.h): drops entries whose displacement from the reference is far from the median
// displacement of their present mesh neighbours in the same viseme. Needs >= 3 such neighbours.
void reject_by_neighbours(const MatchedVisemes& m, const RowMatrixX3f& reference,
                          const std::vector<std::vector<int>>& neighbours, const DensifyOptions& opt,
                          int min_visemes, Presence* present, std::vector<int>* count, DensifyResult* r) {
  const int d = static_cast<int>(present->size());
  const Eigen::Index V = reference.rows();
  std::vector<std::vector<float>> deviation(d, std::vector<float>(V, -1.f));
  std::vector<double> all;
  for (int i = 0; i < d; ++i)
    for (Eigen::Index v = 0; v < V; ++v) {
      if (!(*present)[i][v]) continue;
      double xs[3][64];
      int n = 0;
      for (int u : neighbours[v]) {
        if (!(*present)[i][u] || n == 64) continue;
        const Eigen::RowVector3d du = m.positions[i].row(u) - reference.row(u).cast<double>();
        for (int c = 0; c < 3; ++c) xs[c][n] = du[c];
        ++n;
      }
      if (n < 3) continue;
      Eigen::RowVector3d med;
      for (int c = 0; c < 3; ++c) {
        std::nth_element(xs[c], xs[c] + n / 2, xs[c] + n);
        med[c] = xs[c][n / 2];
      }
      const Eigen::RowVector3d dv = m.positions[i].row(v) - reference.row(v).cast<double>();
      deviation[i][v] = static_cast<float>((dv - med).norm());
      all.push_back(deviation[i][v]);
    }
  r->neighbour_threshold_mm = std::max(opt.neighbour_floor_mm, opt.neighbour_factor * median_of(all));
  r->rejected_neighbour.assign(d, 0);
  // Decide on the deviations computed before any removal (a bad entry must not protect or condemn its
  // neighbours by the order of the loop); the worst entries of a vertex go first while it keeps enough.
  for (Eigen::Index v = 0; v < V; ++v) {
    if (exempt(m, opt, v)) continue;
    std::vector<std::pair<float, int>> bad;
    for (int i = 0; i < d; ++i)
      if (deviation[i][v] > r->neighbour_threshold_mm) bad.emplace_back(deviation[i][v], i);
    std::sort(bad.rbegin(), bad.rend());
    for (const auto& [dev, i] : bad) {
      if ((*count)[v] <= min_visemes) break;
      (*present)[i][v] = 0;
      --(*count)[v];
      ++r->rejected_neighbour[i];
    }
  }
}

// Test 2 (densify.h): per vertex, the entry with the largest deleted residual goes while it exceeds the
// threshold and the vertex keeps more than min_visemes entries; refit after each removal.
void reject_by_residual(const MatchedVisemes& m, const Eigen::MatrixXd& beta, const DensifyOptions& opt,
                        int min_visemes, Presence* present, std::vector<int>* count, DensifyResult* r) {
  const int d = static_cast<int>(beta.rows());
  const Eigen::Index V = static_cast<Eigen::Index>(count->size());
  // The full prior everywhere, the rim included: an outlier is judged against a well-regularised fit (with
  // the rim's lighter prior the test drops more good rim entries: on the unseen-lips variant 15 instead of
  // 11 at /m/, and the rim error rises from 1.26 to 1.36 mm).
  PatternSolver solver(beta, opt.viseme_weights, opt.ridge, &opt.prior_modes, opt.prior_weight);
  std::vector<double> all;
  for (Eigen::Index v = 0; v < V; ++v) {
    if ((*count)[v] < min_visemes) continue;
    const std::uint64_t mask = mask_of(*present, v);
    const Eigen::MatrixXd theta = solver.solve(m, v, mask);
    for (int i = 0; i < d; ++i)
      if (mask >> i & 1) all.push_back(solver.deleted_residual(m, v, mask, theta, i));
  }
  r->residual_threshold_mm = std::max(opt.residual_floor_mm, opt.residual_factor * median_of(all));
  r->rejected_residual.assign(d, 0);
  for (Eigen::Index v = 0; v < V; ++v) {
    while ((*count)[v] > min_visemes && !exempt(m, opt, v)) {
      const std::uint64_t mask = mask_of(*present, v);
      const Eigen::MatrixXd theta = solver.solve(m, v, mask);
      int worst = -1;
      double worst_e = r->residual_threshold_mm;
      for (int i = 0; i < d; ++i)
        if (mask >> i & 1) {
          const double e = solver.deleted_residual(m, v, mask, theta, i);
          if (e > worst_e) worst_e = e, worst = i;
        }
      if (worst < 0) break;
      (*present)[worst][v] = 0;
      --(*count)[v];
      ++r->rejected_residual[worst];
    }
  }
}

// β_i from the current dense model: min Σ_v present ‖x_i(v) − mean(v) − U_v β‖² (q × q).
void refine_beta(const MatchedVisemes& m, const Presence& present, const std::vector<std::uint8_t>& solved,
                 const Eigen::MatrixX3d& mean,
                 const Eigen::MatrixXd& modes, Eigen::MatrixXd* beta) {
  const int d = static_cast<int>(beta->rows()), q = static_cast<int>(beta->cols());
  for (int i = 0; i < d; ++i) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(q, q);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(q);
    for (Eigen::Index v = 0; v < mean.rows(); ++v) {
      if (!solved[v] || !present[i][v]) continue;
      const Eigen::MatrixXd U = modes.middleRows(3 * v, 3);
      A += U.transpose() * U;
      b += U.transpose() * (m.positions[i].row(v) - mean.row(v)).transpose();
    }
    const Eigen::VectorXd x = A.ldlt().solve(b);
    if (x.allFinite()) beta->row(i) = x.transpose();
  }
}

// The transfer's refused crossings (MatchedVisemes::refused: the scan's normal disagreed): one comes back
// at a vertex that would otherwise have fewer than min_visemes entries and so stay unsolved. With few scans
// one doubtful entry beats none (4 scans and 2 modes need every viseme at every vertex); a vertex refused in
// several visemes is one the markers place badly (the skin under the nose as the lips round), better
// carried by the extension and the second pass. Measured (moving region, correspondence RMS; unseen-lips
// variant; 4 scans and 2 modes, the CLI tests' build): no test 1.080; 5.017 mm; none back 0.931; 5.382 mm
// (/m/ 1.54 → 4.09 mm); every one a vertex needs 1.067; 5.038 mm; at most one 0.931; 4.915 mm.
// Returns how many come back.
long restore_refused_entries(const MatchedVisemes& m, int min_visemes, Presence* present, std::vector<int>* count,
                             Presence* restored) {
  restored->assign(present->size(), std::vector<std::uint8_t>(count->size(), 0));
  if (m.refused.size() != present->size()) return 0;
  long n = 0;
  for (size_t v = 0; v < count->size(); ++v) {
    if ((*count)[v] >= min_visemes) continue;
    int refused = 0;
    for (const auto& r : m.refused) refused += r[v];
    if ((*count)[v] + refused < min_visemes || refused > 1) continue;
    for (size_t i = 0; i < present->size(); ++i)
      if (m.refused[i][v] && !(*present)[i][v]) (*present)[i][v] = (*restored)[i][v] = 1, ++(*count)[v], ++n;
  }
  return n;
}

// Which vertices eq. 3 is solved for: present in at least min_visemes visemes, and (with min_rcond) a
// normal matrix conditioned well enough. Counts the solved and the ill-conditioned ones into r.
void mark_solved(const Eigen::MatrixXd& alpha, const Presence& present, const std::vector<int>& count,
                 int min_visemes, const DensifyOptions& opt, DensifyResult* r) {
  const size_t V = count.size();
  r->solved.assign(V, 0);
  PatternSolver conditioning(alpha, opt.viseme_weights, opt.ridge);
  const bool check = opt.min_rcond > 0 || opt.diagnostics;
  for (size_t v = 0; v < V; ++v) {
    r->solved[v] = count[v] >= min_visemes;
    if (r->solved[v] && check) {
      const double rc = conditioning.system(mask_of(present, static_cast<Eigen::Index>(v))).rcond;
      if (opt.min_rcond > 0 && rc < opt.min_rcond) r->solved[v] = 0;
      else if (rc < 1e-3) ++r->ill_conditioned;
    }
    r->solved_count += r->solved[v];
  }
}

// Spike measure per mode (DensifyResult::mode_roughness_mm), before the extension past the solved region:
// at one standard deviation of β_k over the visemes.
std::vector<double> mode_roughness(const DensifyResult& r, const std::vector<std::vector<int>>& neighbours) {
  const int d = static_cast<int>(r.beta.rows()), q = static_cast<int>(r.beta.cols());
  std::vector<double> roughness(q, 0.0);
  for (int k = 0; k < q; ++k) {
    const Eigen::VectorXd b = r.beta.col(k);
    const double sd = std::sqrt((b.array() - b.mean()).square().sum() / std::max(1, d - 1));
    double worst = 0;
    for (size_t v = 0; v < r.solved.size(); ++v) {
      if (!r.solved[v]) continue;
      Eigen::Vector3d acc = Eigen::Vector3d::Zero();
      int n = 0;
      for (int u : neighbours[v])
        if (r.solved[u]) acc += r.modes.block<3, 1>(3 * u, k), ++n;
      if (n < 3) continue;
      worst = std::max(worst, sd * (r.modes.block<3, 1>(3 * static_cast<Eigen::Index>(v), k) - acc / n).norm());
    }
    roughness[k] = worst;
  }
  return roughness;
}

// Past the solved region (densify.h): the solved displacement (mean − reference, and the modes) extended
// over every other vertex by the screened Laplace equation (harmonic_extension.h), decaying over
// opt.extension_length_mm; r.weight is the same extension of the solved vertices' 1. Measured (issue 13):
// of the sample's 3606 moving vertices 263 lie outside the solved region, most of them on the jaw line
// below the ear beyond any marker; the 10 mm smoothstep fall-off this replaces left them 2.31 mm RMS from
// their true places (1.98 mm sliding), the extension 0.83 mm.
void extend_beyond_solved(const RowMatrixX3f& reference, const RowMatrixX3i& triangles, const DensifyOptions& opt,
                          DensifyResult* r) {
  const Eigen::Index V = reference.rows();
  const int q = static_cast<int>(r->modes.cols());
  const int cols = 1 + 3 + 3 * q;  // the weight, the displacement of the mean, the mode vectors
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(V, cols);
  for (Eigen::Index v = 0; v < V; ++v) {
    if (!r->solved[v]) continue;
    x(v, 0) = 1;
    x.block<1, 3>(v, 1) = r->mean.row(v) - reference.row(v).cast<double>();
    for (int k = 0; k < q; ++k) x.block<1, 3>(v, 4 + 3 * k) = r->modes.block<3, 1>(3 * v, k).transpose();
  }
  extend_harmonically(triangles, r->solved, &reference, {.decay_length_mm = opt.extension_length_mm}, &x);
  r->weight = x.col(0);
  for (Eigen::Index v = 0; v < V; ++v) {
    if (r->solved[v]) continue;
    r->mean.row(v) = reference.row(v).cast<double>() + x.block<1, 3>(v, 1);
    for (int k = 0; k < q; ++k) r->modes.block<3, 1>(3 * v, k) = x.block<1, 3>(v, 4 + 3 * k).transpose();
  }
}

// The inner lip's fill (below) as a linear system over its free vertices: the graph Laplacian L restricted
// to the free and solved vertices (the others left out: no flux across them), (Lx)_w = deg(w)·x_w − Σ x_u.
// Rows: one per vertex w that is free or solved and is a free vertex or its neighbour; the free columns go
// into `A` (rows × free), the solved values (the rows' known part, moved to the right) into `b`.
struct LaplacianRows {
  Eigen::SparseMatrix<double> A;
  Eigen::MatrixXd b;
};

LaplacianRows laplacian_rows(const std::vector<int>& rows, const std::vector<int>& unknown,
                             const std::vector<std::uint8_t>& solved, const Neighbours& neighbours, int free_count,
                             const std::function<Eigen::RowVectorXd(int)>& value, int cols) {
  std::vector<Eigen::Triplet<double>> entries;
  LaplacianRows out;
  out.b = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), cols);
  for (size_t i = 0; i < rows.size(); ++i) {
    const int w = rows[i], row = static_cast<int>(i);
    double degree = 0;
    for (int u : neighbours[w]) {
      if (unknown[u] >= 0) entries.emplace_back(row, unknown[u], -1.0), degree += 1;
      else if (solved[u]) out.b.row(row) += value(u), degree += 1;
    }
    if (unknown[w] >= 0) entries.emplace_back(row, unknown[w], degree);
    else out.b.row(row) -= degree * value(w);
  }
  out.A.resize(static_cast<Eigen::Index>(rows.size()), free_count);
  out.A.setFromTriplets(entries.begin(), entries.end());
  return out;
}

// The inner lip (MatchedVisemes::inner_lip, normal_transfer.h) has no entries but the reference's, so eq. 3
// is not solved there: its displacement from the reference (mean − reference, and every mode) is filled in
// between its solved neighbours (the rim and the skin beyond the band) by the smoothest surface through
// them: minimise ‖L x‖² (thin plate: it carries the skin's slope on into the band, as the lip's curl does)
// + λ·xᵀL x (membrane: it keeps the fill from overshooting where the two sides disagree), λ =
// DensifyOptions::inner_lip_membrane_weight. Normal equations (LᵀL + λ L_ff) x = Lᵀb + λ b_ff, one sparse
// Cholesky solve for all 3 + 3q columns. The vertices count as solved afterwards.
void fill_inner_lip(const MatchedVisemes& m, const RowMatrixX3f& reference, const Neighbours& neighbours,
                    double membrane_weight, DensifyResult* r) {
  const Eigen::Index V = reference.rows();
  const int q = static_cast<int>(r->modes.cols()), cols = 3 + 3 * q;
  std::vector<int> unknown(V, -1), free;
  for (Eigen::Index v = 0; v < V; ++v)
    if (static_cast<size_t>(v) < m.inner_lip.size() && m.inner_lip[v] && !r->solved[v])
      unknown[v] = static_cast<int>(free.size()), free.push_back(static_cast<int>(v));
  if (free.empty()) return;
  const auto displacement = [&](int v) {
    Eigen::RowVectorXd x(cols);
    x.head<3>() = r->mean.row(v) - reference.row(v).cast<double>();
    for (int k = 0; k < q; ++k) x.segment<3>(3 + 3 * k) = r->modes.block<3, 1>(3 * v, k).transpose();
    return x;
  };
  std::vector<int> rows;  // the free vertices and their free or solved neighbours
  std::vector<std::uint8_t> listed(V, 0);
  for (int v : free) {
    listed[v] = 1, rows.push_back(v);
    for (int u : neighbours[v])
      if (!listed[u] && (unknown[u] >= 0 || r->solved[u])) listed[u] = 1, rows.push_back(u);
  }
  const int n = static_cast<int>(free.size());
  const LaplacianRows thin_plate = laplacian_rows(rows, unknown, r->solved, neighbours, n, displacement, cols);
  const LaplacianRows membrane = laplacian_rows(free, unknown, r->solved, neighbours, n, displacement, cols);
  Eigen::SparseMatrix<double> normal = thin_plate.A.transpose() * thin_plate.A;
  normal += membrane_weight * membrane.A;
  Eigen::SparseMatrix<double> guard(n, n);  // a piece with no solved neighbour gets zero, not a singular system
  guard.setIdentity();
  normal += 1e-9 * guard;
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  if (solver.info() != Eigen::Success) throw Error("densify: the inner lip's fill did not factorise");
  const Eigen::MatrixXd x = solver.solve(thin_plate.A.transpose() * thin_plate.b + membrane_weight * membrane.b);
  for (int i = 0; i < n; ++i) {
    const int v = free[i];
    r->mean.row(v) = reference.row(v).cast<double>() + x.block<1, 3>(i, 0);
    for (int k = 0; k < q; ++k) r->modes.block<3, 1>(3 * v, k) = x.block<1, 3>(i, 3 + 3 * k).transpose();
    r->solved[v] = 1;
  }
  r->solved_count += n;
  r->inner_lip_filled = n;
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
  // (A plain solve needs no mesh: the leave-one-out models skip it.)
  const bool need_mesh = opt.reject_outliers || opt.diagnostics || opt.unfold.rounds > 0 ||
                         std::find(m.inner_lip.begin(), m.inner_lip.end(), 1) != m.inner_lip.end();
  const Neighbours neighbours = need_mesh ? vertex_neighbours(triangles, V) : Neighbours{};

  // The entries: the transfer's, less the outliers. Without a prior, dropping entries can leave a vertex's
  // fit ill-determined (worse than the outlier it removes: the synthetic test's inner-lip RMS doubles), so
  // the tests run only with a prior.
  Presence present = m.present;
  std::vector<int> count(V, 0);
  for (Eigen::Index v = 0; v < V; ++v)
    for (int i = 0; i < d; ++i) count[v] += present[i][v];
  r.restored_refused = restore_refused_entries(m, min_visemes, &present, &count, &r.restored);
  r.rejected_neighbour.assign(d, 0);
  r.rejected_residual.assign(d, 0);
  if (opt.reject_outliers && opt.prior_modes.size() > 0) {
    reject_by_neighbours(m, reference, neighbours, opt, min_visemes, &present, &count, &r);
    if (opt.residual_test) reject_by_residual(m, alpha, opt, min_visemes, &present, &count, &r);
  }
  r.viseme_count = count;
  r.present = present;
  mark_solved(alpha, present, count, min_visemes, opt, &r);

  // Eq. 3 per vertex with β = α (eq. 4), then optionally alternating β and the dense modes.
  r.mean = reference.cast<double>();
  r.modes = Eigen::MatrixXd::Zero(3 * V, q);
  r.beta = alpha;
  r.residual_history.push_back(solve_vertices(m, present, r.beta, opt, r.solved, &r.mean, &r.modes));
  for (int it = 0; it < opt.refinement_iterations; ++it) {
    refine_beta(m, present, r.solved, r.mean, r.modes, &r.beta);
    r.residual_history.push_back(solve_vertices(m, present, r.beta, opt, r.solved, &r.mean, &r.modes));
  }
  fill_inner_lip(m, reference, neighbours, opt.inner_lip_membrane_weight, &r);
  // The modes smoothed where the visemes' α fold the skin (unfold.h), before the extension carries
  // them on.
  if (opt.unfold.rounds > 0)
    r.unfold = unfold_modes(r.mean, triangles, neighbours, r.solved, r.beta, opt.unfold, &r.modes);

  if (opt.extension_length_mm > 0) {
    extend_beyond_solved(reference, triangles, opt, &r);
  } else {  // no extension: unsolved vertices keep the reference and zero modes
    r.weight = Eigen::VectorXd::Zero(V);
    for (Eigen::Index v = 0; v < V; ++v) r.weight[v] = r.solved[v] ? 1.0 : 0.0;
  }
  // … and the mean where the reference's noise tangled its triangles.
  if (opt.unfold.rounds > 0) r.unfold_mean = unfold_mean(triangles, neighbours, opt.unfold, &r.mean);
  r.mode_roughness_mm = opt.diagnostics ? mode_roughness(r, neighbours) : std::vector<double>(q, 0.0);
  return r;
}

Eigen::MatrixX3d dense_shape(const DensifyResult& model, const Eigen::VectorXd& alpha) {
  return linear_shape(model.mean, model.modes, alpha);  // eq. 3
}

}  // namespace dh
