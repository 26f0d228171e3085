// Lip-closure measures of a built sample against its truth (issue 17), shared by the default-sample and the
// hard-variant tests: the reference's mouth-rim vertices (its boundary loop between the lips), how far they
// move from the reference viseme to another in the model and in truth, the model's error there, and the
// floor: eq. 3 solved from perfectly matched points (every viseme's true locations) with the same β.
#pragma once

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dense/built_sample.h"

namespace dh::test {

inline double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

inline int viseme_index(const BuiltSample& s, const std::string& label) {
  for (size_t i = 0; i < s.build.visemes.size(); ++i)
    if (s.build.visemes[i].label == label) return static_cast<int>(i);
  return -1;
}

// The model vertices on the mouth rim: the reference's opening inside the sparse coverage, as the transfer
// found it (MatchedVisemes::on_rim).
inline std::vector<int> mouth_rim_vertices(const BuiltSample& s) {
  std::vector<int> rim;
  for (size_t v = 0; v < s.build.matched.on_rim.size(); ++v)
    if (s.build.matched.on_rim[v]) rim.push_back(static_cast<int>(v));
  return rim;
}

// True locations of every model vertex at every viseme (model frame): d × (V × 3).
inline std::vector<Eigen::MatrixX3d> true_viseme_locations(const BuiltSample& s) {
  std::vector<Eigen::MatrixX3d> out;
  const Eigen::Index V = s.build.reference_head.rows();
  for (const auto& scan : s.data.scans) {
    const RowMatrixX3f X = s.data.face.deformed(scan.weights);
    Eigen::MatrixX3d T(V, 3);
    for (Eigen::Index v = 0; v < V; ++v) T.row(v) = model_frame_location(s, s.data.face, X, static_cast<int>(v)).transpose();
    out.push_back(std::move(T));
  }
  return out;
}

// The floor: per vertex, least squares of its true locations over the visemes on G = [1 β] (eq. 3), β =
// the fitted α; returns the floor model's shape at viseme `at`.
inline Eigen::MatrixX3d floor_shape(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth, int at) {
  const int d = static_cast<int>(s.build.visemes.size());
  const int q = static_cast<int>(s.build.visemes[0].fit.alpha.size());
  Eigen::MatrixXd G(d, q + 1);
  for (int i = 0; i < d; ++i) G(i, 0) = 1, G.row(i).tail(q) = s.build.visemes[i].fit.alpha.transpose();
  const Eigen::LDLT<Eigen::MatrixXd> normal(G.transpose() * G);
  const Eigen::RowVectorXd g = G.row(at);
  const Eigen::Index V = truth[0].rows();
  Eigen::MatrixX3d out(V, 3);
  Eigen::MatrixXd rhs(d, 3);
  for (Eigen::Index v = 0; v < V; ++v) {
    for (int i = 0; i < d; ++i) rhs.row(i) = truth[i].row(v);
    out.row(v) = g * normal.solve(G.transpose() * rhs);
  }
  return out;
}

inline double rms_over(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b, const std::vector<int>& rows) {
  double sum = 0;
  for (int v : rows) sum += (a.row(v) - b.row(v)).squaredNorm();
  return rows.empty() ? 0 : std::sqrt(sum / static_cast<double>(rows.size()));
}

struct RimMeasures {
  int rim_vertices = 0;
  double model_motion_mm = 0, true_motion_mm = 0;  // median |x(to) − x(from)| over the rim
  double error_rms_mm = 0, floor_rms_mm = 0;       // at `to`, over the rim
  double within_2mm = 0;                           // share of rim vertices within 2 mm of their true place
};

inline RimMeasures rim_measures(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth,
                                const std::vector<int>& rim, int from, int to) {
  RimMeasures m;
  m.rim_vertices = static_cast<int>(rim.size());
  const Eigen::MatrixX3d model_from = dense_shape(s.build.dense, s.build.visemes[from].fit.alpha);
  const Eigen::MatrixX3d model_to = dense_shape(s.build.dense, s.build.visemes[to].fit.alpha);
  std::vector<double> model_motion, true_motion;
  int close = 0;
  for (int v : rim) {
    model_motion.push_back((model_to.row(v) - model_from.row(v)).norm());
    true_motion.push_back((truth[to].row(v) - truth[from].row(v)).norm());
    close += (model_to.row(v) - truth[to].row(v)).norm() <= 2.0;
  }
  m.model_motion_mm = median_of(model_motion);
  m.true_motion_mm = median_of(true_motion);
  m.error_rms_mm = rms_over(model_to, truth[to], rim);
  m.floor_rms_mm = rms_over(floor_shape(s, truth, to), truth[to], rim);
  m.within_2mm = rim.empty() ? 0 : static_cast<double>(close) / static_cast<double>(rim.size());
  return m;
}

struct LipClosureReport {
  RimMeasures rim;
  double m_open = 0;                 // the model's mouth opening at the closed viseme (fraction of /a/'s)
  double worst_open_difference = 0;  // largest |model − scan| opening over the open visemes (scan ≥ 30 %)
};

// Measures and prints the lip closure of a built sample: the openings of every viseme (model vs scan), and the
// rim from the reference to the closed viseme `closed`.
inline LipClosureReport report_lip_closure(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth,
                                           const std::vector<int>& rim, int reference, int closed, const char* name) {
  LipClosureReport r;
  r.rim = rim_measures(s, truth, rim, reference, closed);
  std::string openings;
  for (const auto& v : s.build.openings.visemes) {
    char buf[48];
    std::snprintf(buf, sizeof buf, " %s %.0f/%.0f", v.label.c_str(), 100 * v.model_open, 100 * v.scan_open);
    openings += buf;
    if (v.label == s.build.visemes[closed].label) r.m_open = v.model_open;
    if (v.scan_open >= 0.3) r.worst_open_difference = std::max(r.worst_open_difference, std::abs(v.model_open - v.scan_open));
  }
  std::printf("lip closure (%s): mouth openings in %% of /%s/'s, model/scan:%s\n", name,
              s.build.visemes[reference].label.c_str(), openings.c_str());
  std::printf("  rim: %d vertices; /%s/ -> /%s/ median motion model %.2f mm, truth %.2f mm; error at /%s/ %.2f mm RMS, "
              "floor %.2f mm (%.2fx), %.0f %% within 2 mm of their true place\n",
              r.rim.rim_vertices, s.build.visemes[reference].label.c_str(), s.build.visemes[closed].label.c_str(),
              r.rim.model_motion_mm, r.rim.true_motion_mm, s.build.visemes[closed].label.c_str(), r.rim.error_rms_mm,
              r.rim.floor_rms_mm, r.rim.error_rms_mm / r.rim.floor_rms_mm, 100 * r.rim.within_2mm);
  return r;
}

}  // namespace dh::test
