// Sparse model ↔ scan fit by trimmed point-to-plane ICP (paper §4.2; see sparse_scan_fit.h).
#include "dense/sparse_scan_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <numbers>
#include <cmath>

#include "common/linear_shape.h"

namespace dh {
namespace {

struct Frame {
  Eigen::Vector3d centroid;
  Eigen::Matrix3d axes;  // columns = principal axes, largest variance first, right-handed
  double spread;         // sqrt(total variance)
};

Frame principal_frame(const Eigen::MatrixX3d& x, const Eigen::VectorXd& w) {
  const double wsum = w.sum();
  Frame f;
  f.centroid = (x.transpose() * w) / wsum;
  const Eigen::MatrixX3d xc = x.rowwise() - f.centroid.transpose();
  const Eigen::Matrix3d cov = xc.transpose() * w.asDiagonal() * xc / wsum;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  f.axes.col(0) = eig.eigenvectors().col(2);
  f.axes.col(1) = eig.eigenvectors().col(1);
  f.axes.col(2) = f.axes.col(0).cross(f.axes.col(1));
  f.spread = std::sqrt(std::max(0.0, cov.trace()));
  return f;
}

// The 24 rotations that map coordinate axes onto coordinate axes (signed permutations with det +1).
std::vector<Eigen::Matrix3d> axis_rotations() {
  std::vector<Eigen::Matrix3d> out;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms)
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
      for (int r = 0; r < 3; ++r) m(r, p[r]) = (signs >> r & 1) ? -1 : 1;
      if (m.determinant() > 0) out.push_back(m);
    }
  return out;
}

// The wider set a failed fit falls back on: each axis rotation also turned by ±45° about each axis (168),
// for scans whose principal axes are not the markers' (two spreads nearly equal: the axes turn freely).
std::vector<Eigen::Matrix3d> fallback_rotations() {
  std::vector<Eigen::Matrix3d> out;
  for (const Eigen::Matrix3d& r : axis_rotations()) {
    out.push_back(r);
    for (int axis = 0; axis < 3; ++axis)
      for (double angle : {-0.25 * std::numbers::pi, 0.25 * std::numbers::pi})
        out.push_back(r * Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)).toRotationMatrix());
  }
  return out;
}

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

struct State {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double s = 1;
  Eigen::VectorXd alpha;
};

struct Correspondences {
  std::vector<Eigen::Vector3d> y, c, n;  // per used marker, scan units
  std::vector<double> dist_mm;
  std::vector<std::uint8_t> valid;       // closest point not on the boundary
};

// The markers a pass works on (all that take part, or the coarse search's subsample) with their rigidity
// ρ_i, and the last closest triangle of each (a hint for the next search; empty = no hints).
struct MarkerSet {
  std::vector<int> markers;
  std::vector<double> rigidity;  // per entry of markers: ρ_i (pose steps)
  std::vector<int> hints;

  void reset_hints() { hints.assign(markers.size(), -1); }
};

// A coarse candidate: one of the 24 axis rotations (at one coarse scale) after a few rigid steps.
struct Candidate {
  double score;  // trimmed RMS (mm)
  int id;
  State st;
};

class Fitter {
 public:
  Fitter(const SparseModel& model, const MeshSurface& scan, const ScanFitOptions& opt)
      : model_(model), scan_(scan), opt_(opt), q_(model.mode_count()) {
    if (opt.markers.empty()) {
      for (int i = 0; i < model.marker_count(); ++i) all_.markers.push_back(i);
    } else {
      all_.markers = opt.markers;
    }
    // Rigidity ρ_i = 1 / (1 + (m_i/τ)²), m_i = sqrt(Σ_k σ_k² |u_k,i|²) the RMS motion of marker i in the
    // capture (mm): HEAD markers ≈ 1, lips ≈ 0.
    std::vector<double> motion;
    for (int i : all_.markers) {
      double m2 = 0;
      for (int k = 0; k < q_; ++k) m2 += model.sigma[k] * model.sigma[k] * model.modes.middleRows<3>(3 * i).col(k).squaredNorm();
      motion.push_back(std::sqrt(m2));
    }
    const double tau = opt.rigid_motion_mm;
    // Without rigid markers the model has no anchor for its head frame: every marker pulls on the pose
    // and pose and α are fitted jointly.
    anchored_ = !model.rigid_markers.empty();
    for (double m : motion)
      all_.rigidity.push_back(anchored_ && tau > 0 ? 1.0 / (1.0 + (m / tau) * (m / tau)) : 1.0);
  }

  // Stages 2 and 3 from the best coarse candidate. When that fit fails (measured on a face scaled 1.2: 5 of
  // 15 scans, the pose 13–45 mm off on the rigid markers: the scan's principal axes were not the markers'
  // and no axis rotation started near the right pose), from the 8 best of the wider set
  // (fallback_rotations) in turn: the first fit that succeeds wins, else the one of lowest energy. Fits
  // that succeed at once cost nothing more.
  ScanFitResult run() {
    ScanFitResult first;
    first.alpha = Eigen::VectorXd::Zero(q_);
    if (opt_.initial) return refit(*opt_.initial, first);
    const std::vector<Candidate> axis = coarse_alignment(first, false);
    ScanFitResult best = fit_candidate(axis.front(), first);
    if (best.ok || !opt_.fallback_rotations) return best;
    for (const Candidate& c : coarse_alignment(first, true)) {
      if (c.id == fallback_id(axis.front().id)) continue;  // the fallback set's copy of the rotation that failed
      ScanFitResult res = fit_candidate(c, first);
      res.coarse_tries = best.coarse_tries + 1;
      if ((res.ok && !best.ok) || (res.ok == best.ok && res.energy < best.energy)) best = std::move(res);
      else best.coarse_tries = res.coarse_tries;
      if (best.ok) break;
    }
    return best;
  }

 private:
  // The sparse shape X̄ + Σ_k α_k u_k at marker i (eq. 4), head frame.
  Eigen::Vector3d marker(int i, const Eigen::VectorXd& alpha) const {
    return linear_shape_point(model_.mean, model_.modes, alpha, i);
  }

  Correspondences match(const State& st, MarkerSet& set) const {
    Correspondences m;
    const size_t n = set.markers.size();
    m.y.resize(n), m.c.resize(n), m.n.resize(n), m.dist_mm.resize(n), m.valid.resize(n);
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d y = st.s * st.R * marker(set.markers[k], st.alpha) + st.t;
      const int hint = set.hints.empty() ? -1 : set.hints[k];
      const ClosestPointHit hit = scan_.bvh.closest_with_hint(y.cast<float>(), hint);
      if (!set.hints.empty()) set.hints[k] = hit.triangle;
      m.y[k] = y;
      if (hit.triangle < 0) {
        m.valid[k] = 0;
        m.dist_mm[k] = std::numeric_limits<double>::infinity();
        continue;
      }
      m.c[k] = hit.point.cast<double>();
      m.n[k] = scan_.normal_at(hit).cast<double>();
      m.dist_mm[k] = std::sqrt(static_cast<double>(hit.distance_squared)) / unit_;
      m.valid[k] = !scan_.on_boundary(hit);
    }
    return m;
  }

  // Which unknowns a Gauss–Newton step moves.
  static constexpr int kPose = 1, kAlpha = 2, kScale = 4;
  struct Step {
    double rotation = 0, translation_mm = 0, alpha = 0;
  };
  // One Gauss–Newton step over the markers of `markers` with weights w (0 = not taking part); `blocks` says
  // which unknowns move, the others stay fixed. Returns the step sizes.
  Step step(State& st, const Correspondences& m, const std::vector<int>& markers,
            const std::vector<double>& w, int blocks) const {
    const bool with_pose = blocks & kPose, with_alpha = (blocks & kAlpha) && q_ > 0, with_scale = blocks & kScale;
    const int np = with_pose ? 6 : 0, nq = with_alpha ? q_ : 0;
    const int dim = np + nq + (with_scale ? 1 : 0);
    if (dim == 0) return {};
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(dim, dim);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(dim);
    Eigen::Vector3d ybar = Eigen::Vector3d::Zero();
    double wsum = 0;
    int count = 0;
    for (size_t k = 0; k < w.size(); ++k)
      if (w[k] > 0) ybar += w[k] * m.y[k], wsum += w[k], ++count;
    if (count < (with_pose ? 6 : 1) || !(wsum > 0)) return {};
    ybar /= wsum;
    // Jp: d(y − c)/d(ω, δt, δα, δlog s) in fit units (3 × dim); the point-to-plane row is nᵀ·Jp, the
    // point-to-point rows √η·Jp. Point-to-plane alone leaves sliding along a flat patch — and a scale
    // about it — nearly free; the small point-to-point share pins those.
    const double eta = with_scale ? std::max(opt_.point_to_point_weight, 0.3) : opt_.point_to_point_weight;
    Eigen::MatrixXd Jp(3, dim);
    for (size_t k = 0; k < w.size(); ++k) {
      if (!(w[k] > 0)) continue;
      const Eigen::Vector3d& nn = m.n[k];
      const Eigen::Vector3d e = (m.y[k] - m.c[k]) / unit_;
      if (with_pose) {
        const Eigen::Vector3d qv = (m.y[k] - ybar) / unit_;
        Jp.block<3, 3>(0, 0) << 0, qv.z(), -qv.y(), -qv.z(), 0, qv.x(), qv.y(), -qv.x(), 0;  // −[q]×
        Jp.block<3, 3>(0, 3) = Eigen::Matrix3d::Identity() / unit_;
      }
      if (nq > 0) Jp.block(0, np, 3, nq) = (st.s / unit_) * st.R * model_.modes.middleRows<3>(3 * markers[k]);
      if (with_scale) Jp.col(np + nq) = (m.y[k] - st.t) / unit_;
      const Eigen::VectorXd J = Jp.transpose() * nn;
      A.selfadjointView<Eigen::Lower>().rankUpdate(J, w[k]);
      b -= w[k] * J * nn.dot(e);
      if (eta > 0) {
        A.selfadjointView<Eigen::Lower>().rankUpdate(Jp.transpose(), eta * w[k]);
        b -= eta * w[k] * Jp.transpose() * e;
      }
    }
    A = A.selfadjointView<Eigen::Lower>();
    for (int k = 0; k < nq; ++k) {  // prior λ Σ (α_k/σ_k)²
      const double inv_var = opt_.prior_weight / std::max(1e-12, model_.sigma[k] * model_.sigma[k]);
      A(np + k, np + k) += inv_var;
      b[np + k] -= inv_var * st.alpha[k];
    }
    // Damping of the scale step (a trust region, no pull toward any value): trimming must not buy a
    // collapse of the face by a run of small shrinking steps.
    if (with_scale) A(np + nq, np + nq) += opt_.scale_damping;
    // A whisker of damping keeps a step defined when a direction is unobserved (e.g. a flat patch).
    A.diagonal().array() += 1e-9 * (A.diagonal().array().abs().maxCoeff() + 1);
    const Eigen::VectorXd x = A.ldlt().solve(b);
    if (!x.allFinite()) return {};
    return apply_step(st, x, ybar, np, nq, with_scale);
  }

  // Moves the state by the solved step x = (ω, δt, δα, δlog s) (the blocks present), about the weighted
  // marker centroid ybar.
  Step apply_step(State& st, const Eigen::VectorXd& x, const Eigen::Vector3d& ybar, int np, int nq,
                  bool with_scale) const {
    Step out;
    if (np > 0) {
      const Eigen::Matrix3d dR = exp_so3(x.segment<3>(0));
      st.t = dR * (st.t - ybar) + ybar + x.segment<3>(3);
      st.R = dR * st.R;
      // Re-orthonormalise against drift.
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(st.R, Eigen::ComputeFullU | Eigen::ComputeFullV);
      st.R = svd.matrixU() * svd.matrixV().transpose();
      out.rotation = x.segment<3>(0).norm();
      out.translation_mm = x.segment<3>(3).norm() / unit_;
    }
    if (nq > 0) {
      st.alpha += x.segment(np, nq);
      out.alpha = (x.segment(np, nq).array() / model_.sigma.head(nq).array().max(1e-12)).matrix().norm();
    }
    if (with_scale) {
      // Scale about the marker centroid so the step does not drag the face sideways.
      const double ds = std::exp(std::clamp(x[np + nq], -0.5, 0.5));
      st.t = ybar + ds * (st.t - ybar);
      st.s *= ds;
      out.translation_mm = std::max(out.translation_mm, std::abs(x[np + nq]) * 100);
    }
    return out;
  }

  // Trimmed RMS over the nearest `keep` fraction of markers with valid matches (mm).
  double trimmed_score(const Correspondences& m, double keep, std::vector<double>* w) const {
    std::vector<double> d;
    for (size_t k = 0; k < m.valid.size(); ++k)
      if (m.valid[k]) d.push_back(m.dist_mm[k]);
    const size_t n = m.valid.size();
    // Markers with no valid match count as far: a pose that leaves markers off the scan scores badly.
    const size_t kept = std::max<size_t>(1, static_cast<size_t>(keep * n));
    std::vector<double> all = d;
    while (all.size() < n) all.push_back(1e6);
    std::nth_element(all.begin(), all.begin() + (kept - 1), all.end());
    const double cut = all[kept - 1];
    double sum = 0;
    size_t cnt = 0;
    w->assign(n, 0);
    for (size_t k = 0; k < n; ++k)
      if (m.valid[k] && m.dist_mm[k] <= cut) {
        (*w)[k] = 1;
        sum += m.dist_mm[k] * m.dist_mm[k];
        ++cnt;
      }
    const double penalty = static_cast<double>(kept > cnt ? kept - cnt : 0) * 1e4;
    return std::sqrt((sum + penalty) / static_cast<double>(kept));
  }

  // The objective the starts are compared by: truncated quadratic over all markers (an off-surface or
  // boundary match costs the cap) plus the α prior, mm².
  double energy(const Correspondences& m, const State& st) const {
    const double cap = opt_.energy_cap_mm * opt_.energy_cap_mm;
    double e = 0;
    for (size_t k = 0; k < m.valid.size(); ++k)
      e += m.valid[k] ? std::min(cap, m.dist_mm[k] * m.dist_mm[k]) : cap;
    for (int k = 0; k < q_; ++k) e += opt_.prior_weight * std::pow(st.alpha[k] / std::max(1e-12, model_.sigma[k]), 2);
    return e;
  }

  // Trimmed weights (1 = inlier, 0 = not pulling): valid matches within τ = trim_factor × median distance,
  // clamped to [min_inlier_distance, max_inlier_distance].
  std::vector<double> robust_weights(const Correspondences& m) const {
    std::vector<double> d;
    for (size_t k = 0; k < m.valid.size(); ++k)
      if (m.valid[k]) d.push_back(m.dist_mm[k]);
    std::vector<double> w(m.valid.size(), 0.0);
    if (d.empty()) return w;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    const double tau = std::clamp(opt_.trim_factor * d[d.size() / 2], opt_.min_inlier_distance, opt_.max_inlier_distance);
    for (size_t k = 0; k < w.size(); ++k) w[k] = m.valid[k] && m.dist_mm[k] <= tau ? 1.0 : 0.0;
    return w;
  }

  // A few rigid trimmed ICP steps from `st`; returns the trimmed score after them.
  double rigid_steps(State& st, MarkerSet& set) const {
    std::vector<double> w;
    for (int it = 0; it < opt_.coarse_iterations; ++it) {
      const Correspondences m = match(st, set);
      trimmed_score(m, opt_.coarse_keep_fraction, &w);
      step(st, m, set.markers, w, kPose);
    }
    return trimmed_score(match(st, set), opt_.coarse_keep_fraction, &w);
  }

  // Stage 1, coarse alignment: centroids and principal axes (scan: area-weighted triangle centroids), the
  // 24 axis rotations (at each coarse scale) refined by a few rigid steps on a subsample of the markers
  // (every k-th, ~64); the best three again on all markers, returned best first. Fixes unit_.
  std::vector<Candidate> coarse_alignment(const ScanFitResult& res, bool fallback = false) {
    const Eigen::Index f = scan_.triangles.rows();
    Eigen::MatrixX3d cent(f, 3);
    Eigen::VectorXd area(f);
    for (Eigen::Index i = 0; i < f; ++i) {
      const Eigen::Vector3d a = scan_.positions.row(scan_.triangles(i, 0)).cast<double>().transpose();
      const Eigen::Vector3d b = scan_.positions.row(scan_.triangles(i, 1)).cast<double>().transpose();
      const Eigen::Vector3d c = scan_.positions.row(scan_.triangles(i, 2)).cast<double>().transpose();
      cent.row(i) = ((a + b + c) / 3).transpose();
      area[i] = 0.5 * (b - a).cross(c - a).norm() + 1e-30;
    }
    Eigen::MatrixX3d mk(all_.markers.size(), 3);
    for (size_t k = 0; k < all_.markers.size(); ++k)
      mk.row(k) = marker(all_.markers[k], res.alpha).transpose();
    const Frame fs = principal_frame(cent, area);
    const Frame fm = principal_frame(mk, Eigen::VectorXd::Ones(mk.rows()));
    std::vector<double> scales{1.0};
    if (opt_.estimate_scale) {
      // Coarse scales on a grid around the ratio of spreads (steps of 2^¼), each at fixed scale.
      const double s0 = fs.spread / std::max(1e-12, fm.spread);
      unit_ = s0;
      scales.clear();
      for (int k = -4; k <= 4; ++k) scales.push_back(s0 * std::pow(2.0, k / 4.0));
    }
    MarkerSet sub;  // no hints: each candidate starts somewhere else
    const size_t stride = std::max<size_t>(1, all_.markers.size() / 64);
    for (size_t k = 0; k < all_.markers.size(); k += stride)
      sub.markers.push_back(all_.markers[k]), sub.rigidity.push_back(all_.rigidity[k]);
    const auto rots = fallback ? fallback_rotations() : axis_rotations();
    std::vector<Candidate> cands;
    int cand = 0;
    for (double s0 : scales)
      for (size_t r = 0; r < rots.size(); ++r, ++cand) {
        State st;
        st.R = fs.axes * rots[r] * fm.axes.transpose();
        st.s = s0;
        st.t = fs.centroid - s0 * st.R * fm.centroid;
        st.alpha = res.alpha;
        const double score = rigid_steps(st, sub);
        cands.push_back({score, cand, st});
      }
    std::stable_sort(cands.begin(), cands.end(),
                     [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
    cands.resize(std::min<size_t>(fallback ? 8 : 3, cands.size()));
    for (Candidate& c : cands) {
      all_.reset_hints();
      c.score = rigid_steps(c.st, all_);
    }
    std::stable_sort(cands.begin(), cands.end(),
                     [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
    return cands;
  }

  int pose_blocks() const { return kPose | (opt_.estimate_scale ? kScale : 0); }

  // Candidate ids count rotations within each coarse scale: axis rotation a at scale i is fallback rotation 7a.
  static int fallback_id(int axis_id) {
    const int per_scale = static_cast<int>(axis_rotations().size());
    return axis_id / per_scale * 7 * per_scale + 7 * (axis_id % per_scale);
  }

  // Stages 2 and 3 from a given pose and α (ScanFitOptions::initial).
  ScanFitResult refit(const ScanPose& pose, ScanFitResult res) {
    State st;
    st.R = pose.rotation, st.t = pose.translation, st.s = pose.scale;
    st.alpha = pose.alpha.size() == q_ ? pose.alpha : Eigen::VectorXd::Zero(q_);
    unit_ = pose.scale;
    res.candidate = -1;
    res.coarse_tries = 0;
    res.pose_iterations = fit_pose(st);
    std::vector<double> history;
    std::string reason;
    all_.reset_hints();
    res.iterations = fit_shape(st, opt_.max_iterations, &history, &reason);
    res.rms_history = history;
    res.stop_reason = reason;
    finish(st, res);
    return res;
  }

  ScanFitResult fit_candidate(const Candidate& c, const ScanFitResult& start) {
    ScanFitResult res = start;
    res.candidate = c.id;
    res.coarse_score = c.score;
    fit_from(c.st, res);
    return res;
  }

  // Stages 2 and 3 from a coarse pose, into `res`.
  void fit_from(State st, ScanFitResult& res) {
    res.pose_iterations = fit_pose(st);
    const std::vector<Eigen::VectorXd> starts = alpha_starts();
    std::vector<double> history;
    st = best_start(st, starts, history);
    std::string reason;
    all_.reset_hints();
    res.iterations = fit_shape(st, opt_.max_iterations, &history, &reason) +
                     (starts.size() > 1 ? opt_.start_iterations : 0);
    res.rms_history = history;
    res.stop_reason = reason;
    finish(st, res);
  }

  // Stage 2, the pose from the markers speech moves least (rigidity weights ρ_i): with α = 0 the moving
  // markers — the lips of a rounded vowel sit 10 mm and more off the mean — would drag the pose along.
  // Returns the steps taken.
  int fit_pose(State& st) {
    int iterations = 0;
    all_.reset_hints();
    for (int it = 0; it < opt_.pose_iterations; ++it) {
      const Correspondences m = match(st, all_);
      std::vector<double> w = robust_weights(m);
      for (size_t k = 0; k < w.size(); ++k) w[k] *= all_.rigidity[k];
      const Step s = step(st, m, all_.markers, w, pose_blocks());
      ++iterations;
      if (s.rotation < opt_.step_tolerance && s.translation_mm < opt_.step_tolerance * 10) break;
    }
    return iterations;
  }

  // The starts of α for stage 3: the given ones, or α = 0 and ±start_sigmas·σ_k along the first modes.
  std::vector<Eigen::VectorXd> alpha_starts() const {
    std::vector<Eigen::VectorXd> starts = opt_.alpha_starts;
    if (!starts.empty()) return starts;
    starts.push_back(Eigen::VectorXd::Zero(q_));
    if (opt_.multi_start)
      for (int k = 0; k < std::min(q_, opt_.start_modes); ++k)
        for (double sgn : {-opt_.start_sigmas, opt_.start_sigmas}) {
          Eigen::VectorXd a = Eigen::VectorXd::Zero(q_);
          a[k] = sgn * model_.sigma[k];
          starts.push_back(a);
        }
    return starts;
  }

  // Stage 3, shape and pose by alternation: each iteration matches once, moves the pose (ρ-weighted, α
  // fixed), then α (all inliers, pose fixed) against the same tangent planes. The pose stays anchored on
  // the rigid part of the face, α explains the rest. Appends the inlier RMS of every iteration to history;
  // returns the iterations run.
  int fit_shape(State& cur, int max_iterations, std::vector<double>* history, std::string* reason) {
    int iterations = 0;
    *reason = "iteration cap";
    for (int it = 0; it < max_iterations; ++it) {
      Correspondences m = match(cur, all_);
      const auto w = robust_weights(m);
      double sum = 0;
      int cnt = 0;
      for (size_t k = 0; k < w.size(); ++k)
        if (w[k] > 0) sum += m.dist_mm[k] * m.dist_mm[k], ++cnt;
      history->push_back(cnt ? std::sqrt(sum / cnt) : std::numeric_limits<double>::infinity());
      iterations = it + 1;
      if (cnt < 6) {
        *reason = "too few inliers to continue";
        break;
      }
      Step sp, sa;
      if (!anchored_) {
        sp = step(cur, m, all_.markers, w, pose_blocks() | kAlpha);
        sa.alpha = sp.alpha;
      } else if (opt_.refine_pose) {
        std::vector<double> wp = w;
        for (size_t k = 0; k < wp.size(); ++k) wp[k] *= all_.rigidity[k];
        sp = step(cur, m, all_.markers, wp, pose_blocks());
        for (size_t k = 0; k < m.y.size(); ++k)
          m.y[k] = cur.s * cur.R * marker(all_.markers[k], cur.alpha) + cur.t;
      }
      if (anchored_) sa = step(cur, m, all_.markers, w, kAlpha);
      if (sp.rotation < opt_.step_tolerance && sp.translation_mm < opt_.step_tolerance * 10 &&
          sa.alpha < opt_.step_tolerance * 10) {
        *reason = "converged (step below tolerance)";
        break;
      }
    }
    return iterations;
  }

  // Several starts of α (the point-to-surface distance leaves markers free to slide along the skin, so a
  // large mouth opening seen from α = 0 can settle in a wrong but locally flat minimum): each gets a few
  // iterations of stage 3 from the pose; returns the one with the lowest energy (its history in `history`).
  State best_start(const State& pose, const std::vector<Eigen::VectorXd>& starts,
                   std::vector<double>& history) {
    double best_energy = std::numeric_limits<double>::infinity();
    State st = pose;
    for (const Eigen::VectorXd& a0 : starts) {
      State cur = pose;
      cur.alpha = a0;
      std::vector<double> h;
      std::string reason;
      all_.reset_hints();
      fit_shape(cur, starts.size() > 1 ? opt_.start_iterations : 0, &h, &reason);
      const double e = energy(match(cur, all_), cur);
      if (e < best_energy) {
        best_energy = e;
        st = cur;
        history = h;
      }
    }
    return st;
  }

  // The fitted state and its residuals into the result.
  void finish(const State& st, ScanFitResult& res) {
    const Correspondences m = match(st, all_);
    const auto w = robust_weights(m);
    double sum = 0;
    int cnt = 0;
    for (size_t k = 0; k < w.size(); ++k)
      if (w[k] > 0) sum += m.dist_mm[k] * m.dist_mm[k], ++cnt;
    res.energy = energy(m, st);
    res.rotation = st.R;
    res.translation = st.t;
    res.scale = st.s;
    res.alpha = st.alpha;
    // Reported in mm of the head frame: scan distances divided by the fitted scale.
    res.rms = cnt ? std::sqrt(sum / cnt) * unit_ / st.s : std::numeric_limits<double>::infinity();
    const size_t n = all_.markers.size();
    res.inlier_fraction = n == 0 ? 0 : static_cast<double>(cnt) / static_cast<double>(n);
    res.inlier.assign(model_.marker_count(), 0);
    for (size_t k = 0; k < w.size(); ++k) res.inlier[all_.markers[k]] = w[k] > 0;
    res.ok = res.rms <= opt_.max_rms && res.inlier_fraction >= opt_.min_inlier_fraction;
  }

  const SparseModel& model_;
  const MeshSurface& scan_;
  const ScanFitOptions& opt_;
  const int q_;
  bool anchored_ = true;  // the model has rigid markers: the pose comes from the rigid part
  MarkerSet all_;         // the markers taking part
  // Scan units per mm used to measure distances during the fit: fixed (1, or the coarse scale estimate, set
  // by coarse_alignment before any distance is measured), so a growing scale cannot shrink the residuals it
  // is judged by.
  double unit_ = 1.0;
};

}  // namespace

ScanFitResult fit_sparse_model_to_scan(const SparseModel& model, const MeshSurface& scan,
                                       const ScanFitOptions& options) {
  return Fitter(model, scan, options).run();
}

}  // namespace dh
