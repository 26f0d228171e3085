#include "sparse/model_head_motion.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/linear_shape.h"
#include "common/parallel_for.h"
#include "sparse/head_motion.h"

namespace dh {
namespace {

// One frame's observed model markers: their indices and capture positions (3 × k).
struct FrameMarkers {
  std::vector<int> index;
  Eigen::Matrix3Xd capture;
};

FrameMarkers frame_markers(const MarkerSequence& markers, int frame, const std::vector<int>& keep) {
  FrameMarkers f;
  for (size_t j = 0; j < keep.size(); ++j)
    if (markers.is_observed(frame, keep[j])) f.index.push_back(static_cast<int>(j));
  f.capture.resize(3, static_cast<Eigen::Index>(f.index.size()));
  for (size_t k = 0; k < f.index.size(); ++k)
    f.capture.col(static_cast<Eigen::Index>(k)) = markers.position(frame, keep[f.index[k]]).cast<double>();
  return f;
}

// α minimising Σ_j w_j ‖h_j − x̄_j − U_j α‖² + prior Σ_k α_k² / σ_k² over the frame's markers (h: 3 × k, head
// frame).
Eigen::VectorXd fit_coefficients(const FrameMarkers& f, const Eigen::Matrix3Xd& head,
                                 const Eigen::VectorXd& mean, const Eigen::MatrixXd& modes,
                                 const Eigen::VectorXd& weight, const Eigen::VectorXd& prior_diagonal) {
  const Eigen::Index q = modes.cols();
  Eigen::MatrixXd A = prior_diagonal.asDiagonal();
  Eigen::VectorXd b = Eigen::VectorXd::Zero(q);
  for (size_t k = 0; k < f.index.size(); ++k) {
    const int j = f.index[k];
    const auto U = modes.middleRows(3 * j, 3);
    A.noalias() += weight[j] * U.transpose() * U;
    b.noalias() +=
        weight[j] * U.transpose() * (head.col(static_cast<Eigen::Index>(k)) - mean.segment<3>(3 * j));
  }
  return A.ldlt().solve(b);
}

// The rigid transform (R, t) minimising Σ_k w_k ‖R src_k + t − dst_k‖² (weighted Umeyama, no scale).
void weighted_procrustes(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst, const Eigen::VectorXd& w,
                         Eigen::Matrix3d* R, Eigen::Vector3d* t) {
  const double total = w.sum();
  const Eigen::Vector3d cs = src * w / total, cd = dst * w / total;
  const Eigen::Matrix3d H = (dst.colwise() - cd) * w.asDiagonal() * (src.colwise() - cs).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  *R = svd.matrixU() * D * svd.matrixV().transpose();
  *t = cd - *R * cs;
}

// The markers' weights w_j = 1 / (r_j² + μ m_j² + floor²) (header), scaled so that the median marker weighs 1
// (the prior on α is counted in such markers). r_j² under the current poses, α fitted to every marker alike.
Eigen::VectorXd marker_weights(const MarkerSequence& markers, const std::vector<int>& frames,
                               const std::vector<Eigen::Matrix3d>& rotation,
                               const std::vector<Eigen::Vector3d>& translation, const std::vector<int>& keep,
                               const Eigen::VectorXd& mean, const Eigen::MatrixXd& modes,
                               const Eigen::VectorXd& sigma, const Eigen::VectorXd& prior,
                               const ModelHeadMotionOptions& options) {
  const int F = static_cast<int>(frames.size()), M = static_cast<int>(keep.size());
  std::vector<Eigen::VectorXd> sums(F), counts(F);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(M);
  parallel_for(F, options.threads, [&](int i) {
    const FrameMarkers f = frame_markers(markers, frames[i], keep);
    sums[i] = Eigen::VectorXd::Zero(M), counts[i] = Eigen::VectorXd::Zero(M);
    if (f.index.empty()) return;
    const Eigen::Matrix3Xd head = (rotation[i] * f.capture).colwise() + translation[i];
    const Eigen::VectorXd alpha = fit_coefficients(f, head, mean, modes, ones, prior);
    for (size_t k = 0; k < f.index.size(); ++k) {
      const int j = f.index[k];
      sums[i][j] +=
          (head.col(static_cast<Eigen::Index>(k)) - linear_shape_point(mean, modes, alpha, j)).squaredNorm();
      counts[i][j] += 1;
    }
  });
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(M), count = Eigen::VectorXd::Zero(M);
  for (int i = 0; i < F; ++i) sum += sums[i], count += counts[i];
  Eigen::VectorXd weight = Eigen::VectorXd::Zero(M);
  const double floor2 = options.weight_floor_mm * options.weight_floor_mm;
  for (int j = 0; j < M; ++j) {
    if (count[j] == 0) continue;
    const double motion =
        (modes.middleRows(3 * j, 3) * sigma.asDiagonal()).squaredNorm();  // Σ_k σ_k² ‖U_jk‖²
    weight[j] = 1.0 / (sum[j] / count[j] + options.motion_weight * motion + floor2);
  }
  std::vector<double> w(weight.data(), weight.data() + M);
  std::nth_element(w.begin(), w.begin() + M / 2, w.end());
  if (w[M / 2] > 0) weight /= w[M / 2];
  return weight;
}

// One frame's pose: α given the pose, the pose given α, `iterations` times. A frame with fewer than 3
// markers keeps its pose.
void refit_frame(const FrameMarkers& f, const Eigen::VectorXd& mean, const Eigen::MatrixXd& modes,
                 const Eigen::VectorXd& weight, const Eigen::VectorXd& prior, int iterations,
                 Eigen::Matrix3d* R, Eigen::Vector3d* t) {
  if (f.index.size() < 3) return;
  Eigen::VectorXd w(static_cast<Eigen::Index>(f.index.size()));
  for (size_t k = 0; k < f.index.size(); ++k) w[static_cast<Eigen::Index>(k)] = weight[f.index[k]];
  for (int it = 0; it < iterations; ++it) {
    const Eigen::Matrix3Xd head = (*R * f.capture).colwise() + *t;
    const Eigen::VectorXd alpha = fit_coefficients(f, head, mean, modes, weight, prior);
    Eigen::Matrix3Xd predicted(3, head.cols());
    for (size_t k = 0; k < f.index.size(); ++k)
      predicted.col(static_cast<Eigen::Index>(k)) = linear_shape_point(mean, modes, alpha, f.index[k]);
    weighted_procrustes(f.capture, predicted, w, R, t);
  }
}

}  // namespace

ModelHeadMotionResult refine_head_motion_with_model(
    const MarkerSequence& markers, const std::vector<int>& frames,
    const std::vector<Eigen::Matrix3d>& rotation, const std::vector<Eigen::Vector3d>& translation,
    const std::vector<int>& keep, const Eigen::VectorXd& mean, const Eigen::MatrixXd& modes,
    const Eigen::VectorXd& sigma, const ModelHeadMotionOptions& options) {
  const int F = static_cast<int>(frames.size()), M = static_cast<int>(keep.size());
  if (rotation.size() != frames.size() || translation.size() != frames.size())
    throw Error("refine_head_motion_with_model: one pose per frame expected");
  if (mean.size() != 3 * M || modes.rows() != 3 * M || sigma.size() != modes.cols())
    throw Error("refine_head_motion_with_model: the model does not match the kept markers");
  Eigen::VectorXd prior = Eigen::VectorXd::Zero(modes.cols());
  for (Eigen::Index k = 0; k < sigma.size(); ++k)
    prior[k] = options.coefficient_prior / std::max(1e-12, sigma[k] * sigma[k]);

  ModelHeadMotionResult out;
  out.marker_weight =
      marker_weights(markers, frames, rotation, translation, keep, mean, modes, sigma, prior, options);
  std::vector<Eigen::Matrix3d> R = rotation;
  std::vector<Eigen::Vector3d> t = translation;
  parallel_for(F, options.threads, [&](int i) {
    refit_frame(frame_markers(markers, frames[i], keep), mean, modes, out.marker_weight, prior,
                options.iterations, &R[i], &t[i]);
  });

  if (options.smoothing.half_window != 0) {
    std::vector<double> weight(F, 1.0);
    const Eigen::Vector3d centre = Eigen::Map<const Eigen::Matrix3Xd>(mean.data(), 3, M).rowwise().mean();
    PoseSmoothingResult smoothed =
        smooth_rigid_poses(frames, R, t, weight, centre, options.smoothing, options.threads);
    R = std::move(smoothed.rotation);
    t = std::move(smoothed.translation);
  }
  std::vector<double> change(F);
  for (int i = 0; i < F; ++i) change[i] = rotation_angle_deg(R[i] * rotation[i].transpose());
  if (F > 0) {
    out.change_max_deg = *std::max_element(change.begin(), change.end());
    std::nth_element(change.begin(), change.begin() + F / 2, change.end());
    out.change_median_deg = change[F / 2];
  }
  out.rotation = std::move(R);
  out.translation = std::move(t);
  return out;
}

}  // namespace dh
