// Lip-closure measures of a built sample against its truth (issue 17), shared by the default-sample and the
// hard-variant tests: the reference's mouth-rim vertices (its boundary loop between the lips), how far they
// move from the reference viseme to another in the model and in truth, the model's error there, and two
// floors with the same β: eq. 3 solved from every viseme's true places (as if the scans had no noise), and
// from the points a perfect transfer would match on the scans as they are (perfect_transfer_points).
#pragma once

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "common/mesh_boundary.h"
#include "common/surface_distance.h"
#include "dense/built_sample.h"
#include "dense/mouth_opening.h"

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

// The visemes' fitted α, d × q.
inline Eigen::MatrixXd visemes_alpha(const BuiltSample& s) {
  const int d = static_cast<int>(s.build.visemes.size());
  Eigen::MatrixXd alpha(d, s.build.visemes[0].fit.alpha.size());
  for (int i = 0; i < d; ++i) alpha.row(i) = s.build.visemes[i].fit.alpha.transpose();
  return alpha;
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
  double error_rms_mm = 0, floor_rms_mm = 0;       // at `to`, over the rim; the floor from the true places
  double transfer_floor_rms_mm = 0;                // … from a perfect transfer's points on the scans
  double within_2mm = 0;                           // share of rim vertices within 2 mm of their true place
};

inline RimMeasures rim_measures(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth,
                                const std::vector<Eigen::MatrixX3d>& perfect, const std::vector<int>& rim, int from,
                                int to) {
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
  m.transfer_floor_rms_mm = rms_over(floor_shape(s, perfect, to), truth[to], rim);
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
  r.rim = rim_measures(s, truth, perfect_transfer_points(s, truth), rim, reference, closed);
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
              "perfect-transfer floor %.2f mm (%.2fx), floor from the true places %.2f mm (%.2fx), %.0f %% within 2 mm "
              "of their true place\n",
              r.rim.rim_vertices, s.build.visemes[reference].label.c_str(), s.build.visemes[closed].label.c_str(),
              r.rim.model_motion_mm, r.rim.true_motion_mm, s.build.visemes[closed].label.c_str(), r.rim.error_rms_mm,
              r.rim.transfer_floor_rms_mm, r.rim.error_rms_mm / r.rim.transfer_floor_rms_mm, r.rim.floor_rms_mm,
              r.rim.error_rms_mm / r.rim.floor_rms_mm, 100 * r.rim.within_2mm);
  return r;
}

// The transfer's rim entries at the closed viseme against the truth: how many are present, their error
// (and its part along the true rim: sliding), how many the densification dropped; and the model's rim
// error split into the vertices it solved and those the extension past the solved region carried (present
// in too few visemes: the mouth corners).
inline void print_rim_entries(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth,
                              const std::vector<int>& rim, int closed) {
  const MatchedVisemes& m = s.build.matched;
  int present = 0, rejected = 0;
  double sum = 0, along = 0;
  for (const BoundaryLoop& loop : boundary_loops(s.build.model.mean.triangles, static_cast<int>(truth[closed].rows()))) {
    const int n = static_cast<int>(loop.vertices.size());
    for (int k = 0; k < n; ++k) {
      const int v = loop.vertices[k];
      if (!m.on_rim[v] || !m.present[closed][v]) continue;
      const Eigen::RowVector3d error = m.positions[closed].row(v) - truth[closed].row(v);
      const Eigen::RowVector3d tangent =
          (truth[closed].row(loop.vertices[(k + 1) % n]) - truth[closed].row(loop.vertices[(k + n - 1) % n])).normalized();
      ++present;
      rejected += !s.build.dense.present[closed][v];
      sum += error.squaredNorm();
      along += std::pow(error.dot(tangent), 2);
    }
  }
  const Eigen::MatrixX3d model = dense_shape(s.build.dense, s.build.visemes[closed].fit.alpha);
  std::vector<int> solved, filled;
  for (int v : rim) (s.build.dense.solved[v] ? solved : filled).push_back(v);
  const char* label = s.build.visemes[closed].label.c_str();
  std::printf("  rim entries at /%s/: %d of %zu present (error RMS %.2f mm, along the rim %.2f mm), %d dropped by the "
              "outlier tests; model at /%s/: %zu solved rim vertices %.2f mm RMS, %zu carried by the extension %.2f mm\n",
              label, present, rim.size(), present ? std::sqrt(sum / present) : 0.0,
              present ? std::sqrt(along / present) : 0.0, rejected, label, solved.size(),
              rms_over(model, truth[closed], solved), filled.size(), rms_over(model, truth[closed], filled));
}

// The densification of the built sample again, handed better data: other points at the transferred entries
// (`points`, d × V × 3: a perfect transfer's, or the true places; null: the transfer's own), every entry
// present, no mode prior (the true places, every entry and no prior: the floor).
inline DensifyResult densify_with(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>* points, bool all_present,
                                  bool prior) {
  MatchedVisemes mv = s.build.matched;
  for (size_t i = 0; i < mv.positions.size(); ++i) {
    if (points) mv.positions[i] = (*points)[i];
    if (all_present) mv.present[i].assign(mv.present[i].size(), 1);
  }
  DensifyOptions o = s.build.densify_options;
  if (!prior) o.prior_modes.resize(0, 0);
  return densify(mv, visemes_alpha(s), s.build.reference_head, s.build.model.mean.triangles, o);
}

// Rim error at the closed viseme when the densification is handed better data: where the remaining error
// comes from (printed; the first row is the model as built).
inline void print_rim_ladder(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth,
                             const std::vector<int>& rim, int closed) {
  const Eigen::VectorXd alpha = s.build.visemes[closed].fit.alpha;
  const std::vector<Eigen::MatrixX3d> perfect = perfect_transfer_points(s, truth);
  auto rung = [&](const std::vector<Eigen::MatrixX3d>* points, bool all_present, bool prior) {
    return rms_over(dense_shape(densify_with(s, points, all_present, prior), alpha), truth[closed], rim);
  };
  std::printf("  rim ladder (RMS at /%s/, mm): ours %.2f | a perfect transfer's points at the transferred entries %.2f "
              "| the true places there %.2f | every entry present %.2f | and no mode prior (the floor from the true "
              "places) %.2f\n",
              s.build.visemes[closed].label.c_str(), rung(nullptr, false, true), rung(&perfect, false, true),
              rung(&truth, false, true), rung(&truth, true, true), rung(&truth, true, false));
}

}  // namespace dh::test

namespace dh::test {

// Can any model with this β close the lips? The openings of the floor model (eq. 3 from perfectly matched
// points) and of the truth itself, both on the reference's topology, seen as the build sees the model.
inline void print_floor_openings(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth) {
  const int d = static_cast<int>(truth.size());
  std::vector<RowMatrixX3f> true_f(d);
  std::vector<OpeningViseme> views(d);
  for (int i = 0; i < d; ++i) {
    true_f[i] = truth[i].cast<float>();
    views[i].label = s.build.visemes[i].label;
    views[i].model_shape = floor_shape(s, truth, i);
    views[i].scan_positions = &true_f[i];
    views[i].scan_triangles = &s.build.model.mean.triangles;
  }
  MouthOpeningOptions o;
  o.keep_images = false;
  const Eigen::Vector3d mouth = most_moving_centroid(s.build.dense.mean, s.build.dense.modes, s.build.sparse.model.sigma);
  const MouthOpeningResult r = measure_mouth_openings(views, s.build.reference, s.build.model.mean.triangles,
                                                      s.build.openings.frame, mouth, o);
  std::string openings;
  for (const auto& v : r.visemes) {
    char buf[48];
    std::snprintf(buf, sizeof buf, " %s %.0f/%.0f", v.label.c_str(), 100 * v.model_open, 100 * v.scan_open);
    openings += buf;
  }
  std::printf("  openings of the floor model / of the truth (reference topology):%s\n", openings.c_str());
}

// Surface distance (mm, along the reference's edges) from the mouth rim to every model vertex.
inline std::vector<double> distance_from_rim(const BuiltSample& s) {
  return surface_distance(s.build.reference_head, s.build.model.mean.triangles, mouth_rim_vertices(s),
                          std::numeric_limits<double>::infinity());
}

// Where an opening left at the closed viseme comes from: the model's opening there with its vertices
// within X mm of the rim replaced by their true places, for growing X (X < 0: the model as it is).
inline void print_opening_with_true_band(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth, int closed) {
  const std::vector<double> dist = distance_from_rim(s);
  const RowMatrixX3i& t = s.build.model.mean.triangles;
  const RowMatrixX3f true_f = truth[closed].cast<float>();
  const Eigen::Vector3d mouth = most_moving_centroid(s.build.dense.mean, s.build.dense.modes, s.build.sparse.model.sigma);
  MouthOpeningOptions o;
  o.keep_images = false;
  std::string out;
  for (double within : {-1.0, 0.0, 2.0, 4.0, 6.0, 10.0}) {
    std::vector<OpeningViseme> views(2);
    views[0].model_shape = dense_shape(s.build.dense, s.build.visemes[s.build.reference].fit.alpha);
    views[1].model_shape = dense_shape(s.build.dense, s.build.visemes[closed].fit.alpha);
    for (size_t v = 0; v < dist.size(); ++v)
      if (dist[v] <= within) views[1].model_shape.row(static_cast<Eigen::Index>(v)) = truth[closed].row(static_cast<Eigen::Index>(v));
    for (auto& view : views) view.scan_positions = &true_f, view.scan_triangles = &t;
    const MouthOpeningResult r = measure_mouth_openings(views, 0, t, s.build.openings.frame, mouth, o);
    char buf[48];
    if (within < 0) std::snprintf(buf, sizeof buf, " as built %.1f %%", 100 * r.visemes[1].model_open);
    else std::snprintf(buf, sizeof buf, " | %.0f mm: %.1f %%", within, 100 * r.visemes[1].model_open);
    out += buf;
  }
  std::printf("  /%s/ opening with the model's vertices within X of the rim put at their true places:%s\n",
              s.build.visemes[closed].label.c_str(), out.c_str());
}

}  // namespace dh::test
