#include "track/marker_track.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "common/dense_decompositions.h"
#include "common/error.h"
#include "common/linear_shape.h"

namespace dh {

namespace {

// The rigid transform (4×4) taking the capture's head frame onto the model's: Procrustes of the capture's
// rigid reference (head.reference, for head.rigid_markers) onto the model's, matched by label.
Eigen::Matrix4d capture_to_model(const HeadAlignmentResult& head, const SparseModel& model,
                                 const std::vector<int>& capture_of_model, double& rms) {
  std::map<int, int> model_row;  // capture marker -> row of model.rigid_reference
  for (size_t r = 0; r < model.rigid_markers.size(); ++r) {
    const int c = capture_of_model[size_t(model.rigid_markers[r])];
    if (c >= 0) model_row[c] = int(r);
  }
  Eigen::Matrix3Xd src(3, head.rigid_markers.size()), dst(3, head.rigid_markers.size());
  for (size_t k = 0; k < head.rigid_markers.size(); ++k) {
    src.col(Eigen::Index(k)) = head.reference.row(Eigen::Index(k)).transpose();
    dst.col(Eigen::Index(k)) = model.rigid_reference.row(model_row.at(head.rigid_markers[k])).transpose();
  }
  const Eigen::Matrix4d G = rigid_procrustes(src, dst);
  rms = std::sqrt(((G.topLeftCorner<3, 3>() * src).colwise() + G.topRightCorner<3, 1>() - dst)
                      .colwise()
                      .squaredNorm()
                      .mean());
  return G;
}

// For each model marker, its index in the capture (by label), or -1; the labels not found go to `absent`.
std::vector<int> match_labels(const MarkerSequence& markers, const SparseModel& model,
                              std::vector<std::string>& absent) {
  std::map<std::string, int> index;
  for (int m = 0; m < markers.marker_count(); ++m) index[markers.labels[size_t(m)]] = m;
  std::vector<int> capture_of_model(size_t(model.marker_count()), -1);
  for (int i = 0; i < model.marker_count(); ++i) {
    const auto it = index.find(model.labels[size_t(i)]);
    if (it != index.end())
      capture_of_model[size_t(i)] = it->second;
    else
      absent.push_back(model.labels[size_t(i)]);
  }
  return capture_of_model;
}

// The capture's head motion (r->head, r->excluded_frames) and the rigid transform from its head frame into
// the model's (r->rigid_fit_rms_mm). A model built from a stabilised capture (no rigid markers,
// sparse_modes.h compensate_head_motion) takes this capture as stabilised in the same head frame: identity.
Eigen::Matrix4d align_capture(const MarkerSequence& markers, const SparseModel& model,
                              const std::vector<int>& capture_of_model, const std::vector<int>& rigid,
                              const MarkerTrackOptions& options, MarkerTrackResult* r) {
  if (model.rigid_markers.empty()) {
    r->head = identity_head_motion(markers);
    r->excluded_frames = r->head.excluded_frames;
    if (r->head.aligned_frames.empty()) throw Error("no frame shows a marker; nothing to track");
    return Eigen::Matrix4d::Identity();
  }
  if (rigid.size() < 3)
    throw Error("the capture has " + std::to_string(rigid.size()) + " of the model's " +
                std::to_string(model.rigid_markers.size()) + " rigid markers; expected at least 3 (matched by label)");
  r->head = estimate_head_motion(markers, rigid, options.head);
  r->excluded_frames = r->head.excluded_frames;
  if (r->head.aligned_frames.empty()) throw Error("no frame shows 3 rigid markers; nothing to track");
  return capture_to_model(r->head, model, capture_of_model, r->rigid_fit_rms_mm);
}

}  // namespace

MarkerTrackResult track_from_markers(const MarkerSequence& markers, const SparseModel& model,
                                     const MarkerTrackOptions& options) {
  const int N = model.marker_count(), q = model.mode_count();
  MarkerTrackResult r;
  const std::vector<int> capture_of_model = match_labels(markers, model, r.absent_labels);
  std::vector<int> rigid;
  std::vector<char> is_rigid(size_t(N), 0);
  for (int i : model.rigid_markers) {
    is_rigid[size_t(i)] = 1;
    if (capture_of_model[size_t(i)] >= 0) rigid.push_back(capture_of_model[size_t(i)]);
  }
  const Eigen::Matrix4d G = align_capture(markers, model, capture_of_model, rigid, options, &r);

  // Per-marker normal-equation terms.
  std::vector<Eigen::MatrixXd> gram(static_cast<size_t>(N));
  Eigen::MatrixXd all = Eigen::MatrixXd::Zero(q, q);
  for (int i = 0; i < N; ++i) {
    if (is_rigid[size_t(i)]) continue;
    gram[size_t(i)] = model.modes.middleRows(3 * i, 3).transpose() * model.modes.middleRows(3 * i, 3);
    all += gram[size_t(i)];
  }
  Eigen::VectorXd prior = Eigen::VectorXd::Zero(q);
  for (int k = 0; k < q; ++k)
    prior[k] = options.noise_mm > 0 ? std::pow(options.noise_mm / model.sigma[k], 2) : 0.0;

  const int T = int(r.head.aligned_frames.size());
  Track& track = r.track;
  track.mode_names = default_mode_names(q);
  track.times.resize(T);
  track.coefficients.resize(T, q);
  r.frames = r.head.aligned_frames;
  r.residual_rms.resize(T);
  r.missing.resize(T);
  Eigen::MatrixXd normal(q, q);
  Eigen::VectorXd rhs(q), alpha(q);
  std::vector<Eigen::Vector3d> y(static_cast<size_t>(N));  // observed positions in the model frame
  std::vector<char> seen(static_cast<size_t>(N));
  for (int row = 0; row < T; ++row) {
    const int t = r.head.aligned_frames[size_t(row)];
    const Eigen::Matrix3d R = G.topLeftCorner<3, 3>() * r.head.rotation[size_t(row)];
    const Eigen::Vector3d c =
        G.topLeftCorner<3, 3>() * r.head.translation[size_t(row)] + G.topRightCorner<3, 1>();
    normal = all;
    normal.diagonal() += prior;
    rhs.setZero();
    int missing = 0, observed = 0;
    for (int i = 0; i < N; ++i) {
      if (is_rigid[size_t(i)]) continue;
      const int m = capture_of_model[size_t(i)];
      seen[size_t(i)] = m >= 0 && markers.is_observed(t, m);
      if (!seen[size_t(i)]) {
        normal -= gram[size_t(i)], ++missing;
        continue;
      }
      y[size_t(i)] = R * markers.position(t, m).cast<double>() + c;
      rhs += model.modes.middleRows(3 * i, 3).transpose() * (y[size_t(i)] - model.mean.segment<3>(3 * i));
      ++observed;
    }
    alpha = normal.ldlt().solve(rhs);
    const Eigen::VectorXd fitted = linear_shape(model.mean, model.modes, alpha);
    double sum = 0;
    for (int i = 0; i < N; ++i)
      if (!is_rigid[size_t(i)] && seen[size_t(i)])
        sum += (fitted.segment<3>(3 * i) - y[size_t(i)]).squaredNorm();
    r.residual_rms[row] = observed ? std::sqrt(sum / observed) : 0.0;
    r.missing[row] = missing;
    track.times[row] = t / markers.rate_hz;
    track.coefficients.row(row) = alpha.cast<float>().transpose();
  }
  track.rate_hz = uniform_rate(track.times);
  r.warnings = implausible_marker_track(r, model);
  return r;
}

std::vector<std::string> implausible_marker_track(const MarkerTrackResult& r, const SparseModel& model) {
  constexpr double kRigidMm = 3, kResidualMm = 3, kSigmas = 15;
  std::vector<std::string> warnings;
  char line[320];
  if (r.rigid_fit_rms_mm > kRigidMm) {
    std::snprintf(
        line, sizeof line,
        "the capture's rigid markers lie %.1f mm RMS from the model's rigid reference (expected under "
        "%.0f mm for the model's speaker and marker set-up)",
        r.rigid_fit_rms_mm, kRigidMm);
    warnings.emplace_back(line);
  }
  if (r.residual_rms.size() > 0) {
    std::vector<double> v(r.residual_rms.data(), r.residual_rms.data() + r.residual_rms.size());
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    const double median = v[v.size() / 2];
    if (median > kResidualMm) {
      std::snprintf(line, sizeof line,
                    "the model's modes explain the capture's markers to %.1f mm (median per frame; expected "
                    "about the marker noise): another speaker, marker placement or unit?",
                    median);
      warnings.emplace_back(line);
    }
  }
  const Eigen::MatrixXf& a = r.track.coefficients;
  int worst_mode = -1, worst_row = 0;
  double worst = 0;
  for (Eigen::Index k = 0; k < a.cols() && k < model.sigma.size(); ++k)
    for (Eigen::Index row = 0; row < a.rows(); ++row)
      if (model.sigma[k] > 0 && std::abs(a(row, k)) / model.sigma[k] > worst)
        worst = std::abs(a(row, k)) / model.sigma[k], worst_mode = static_cast<int>(k),
        worst_row = static_cast<int>(row);
  if (worst > kSigmas) {
    std::snprintf(line, sizeof line,
                  "mode %d reaches %.0f sigma of the model's capture (frame %d; expected within a few)",
                  worst_mode + 1, worst, r.frames[static_cast<size_t>(worst_row)]);
    warnings.emplace_back(line);
  }
  return warnings;
}

}  // namespace dh
