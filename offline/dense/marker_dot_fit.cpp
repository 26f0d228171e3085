#include "dense/marker_dot_fit.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace dh {
namespace {

// Marker j's dot: the dot nearest its prediction, within the radius, whose own nearest marker is j.
std::vector<int> mutual_nearest(const Eigen::MatrixX3d& predicted, const Eigen::MatrixX3d& dots, double radius) {
  const Eigen::Index N = predicted.rows(), D = dots.rows();
  std::vector<int> marker_of_dot(D, -1), dot_of_marker(N, -1);
  std::vector<double> marker_distance(N, radius);
  for (Eigen::Index k = 0; k < D; ++k) {
    double best = std::numeric_limits<double>::infinity();
    for (Eigen::Index j = 0; j < N; ++j) {
      const double d = (predicted.row(j) - dots.row(k)).norm();
      if (d < best) best = d, marker_of_dot[k] = static_cast<int>(j);
      if (d < marker_distance[j]) marker_distance[j] = d, dot_of_marker[j] = static_cast<int>(k);
    }
  }
  for (Eigen::Index j = 0; j < N; ++j)
    if (dot_of_marker[j] >= 0 && marker_of_dot[dot_of_marker[j]] != j) dot_of_marker[j] = -1;
  return dot_of_marker;
}

// The equation in the header, for the current matches.
Eigen::VectorXd coefficients_from_dots(const SparseModel& model, const Eigen::MatrixX3d& dots,
                                       const std::vector<int>& dot, double prior_weight) {
  const int q = model.mode_count();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(q, q);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(q);
  for (int k = 0; k < q; ++k) A(k, k) = prior_weight / (model.sigma[k] * model.sigma[k]);
  for (size_t j = 0; j < dot.size(); ++j) {
    if (dot[j] < 0) continue;
    const auto U = model.modes.middleRows(3 * static_cast<Eigen::Index>(j), 3);
    A.noalias() += U.transpose() * U;
    b.noalias() += U.transpose() * (dots.row(dot[j]).transpose() - model.mean.segment<3>(3 * static_cast<Eigen::Index>(j)));
  }
  return A.ldlt().solve(b);
}

}  // namespace

MarkerDotFitResult fit_sparse_model_to_dots(const SparseModel& model, const Eigen::MatrixX3d& dots,
                                            const Eigen::VectorXd& alpha, const MarkerDotFitOptions& options) {
  const int N = model.marker_count();
  MarkerDotFitResult r;
  r.alpha = alpha;
  r.dot = mutual_nearest(model.shape(alpha), dots, options.match_radius_mm);
  const auto count = [](const std::vector<int>& dot) {
    int n = 0;
    for (int k : dot) n += k >= 0;
    return n;
  };
  r.matched = count(r.dot);
  if (r.matched < options.min_matched_fraction * N || r.matched < model.mode_count() + 3) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "too few dots matched (%d of %d markers)", r.matched, N);
    r.stop_reason = buf;
    r.sparse = model.shape(alpha);
    return r;
  }
  r.used = true;
  for (int pass = 1;; ++pass) {
    r.alpha = coefficients_from_dots(model, dots, r.dot, options.prior_weight);
    r.passes = pass;
    std::vector<int> again = mutual_nearest(model.shape(r.alpha), dots, options.match_radius_mm);
    if (again == r.dot) {
      r.stop_reason = "matches unchanged";
      break;
    }
    r.dot = std::move(again);
    if (pass >= options.passes) {
      r.alpha = coefficients_from_dots(model, dots, r.dot, options.prior_weight);
      r.stop_reason = "pass cap";
      break;
    }
  }
  r.matched = count(r.dot);
  r.sparse = model.shape(r.alpha);
  double sum = 0;
  for (int j = 0; j < N; ++j)
    if (r.dot[j] >= 0) {
      sum += (r.sparse.row(j) - dots.row(r.dot[j])).squaredNorm();
      r.sparse.row(j) = dots.row(r.dot[j]);
    }
  r.rms_mm = std::sqrt(sum / std::max(1, r.matched));
  return r;
}

}  // namespace dh
