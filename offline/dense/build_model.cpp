// The whole offline stage (see build_model.h).
#include "dense/build_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "common/error.h"
#include "common/parallel_for.h"
#include "common/timing.h"
#include "dense/folded_triangles.h"
#include "formats/triangulation_file.h"

namespace dh {
namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// The model seen from the front: along the sparse mesh's frontal axis, up towards the rigid (head) markers
// from the mean of the others (the face below them), or the head frame's y when there are none.
FrontViewFrame front_view_frame(const BuildResult& r) {
  FrontViewFrame frame;
  frame.axis = r.triangulation.frontal_axis;
  const SparseModel& m = r.sparse.model;
  const Eigen::MatrixX3d mean = m.shape(Eigen::VectorXd::Zero(m.mode_count()));
  if (!m.rigid_markers.empty() && static_cast<Eigen::Index>(m.rigid_markers.size()) < mean.rows()) {
    Eigen::Vector3d rigid = Eigen::Vector3d::Zero();
    for (int i : m.rigid_markers) rigid += mean.row(i).transpose();
    rigid /= static_cast<double>(m.rigid_markers.size());
    const Eigen::Vector3d all = mean.colwise().mean().transpose();
    const Eigen::Vector3d rest = (all * static_cast<double>(mean.rows()) - rigid * static_cast<double>(m.rigid_markers.size())) /
                                 static_cast<double>(mean.rows() - static_cast<Eigen::Index>(m.rigid_markers.size()));
    const Eigen::Vector3d up = rigid - rest;
    if ((up - up.dot(frame.axis) * frame.axis).norm() > 1e-6 * up.norm()) frame.up = up;
  }
  return frame;
}

}  // namespace

std::vector<double> distances_to_scan(const Eigen::MatrixX3d& points, const MeshSurface& scan, const ScanFitResult& fit) {
  std::vector<double> d(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d y = fit.scale * fit.rotation * points.row(i).transpose() + fit.translation;
    const ClosestPointHit hit = scan.bvh.closest(y.cast<float>());
    d[i] = std::sqrt(static_cast<double>(hit.distance_squared)) / fit.scale;
  }
  return d;
}

namespace {

// The progress lines and the stage timings of one build.
class StageLog {
 public:
  StageLog(const BuildOptions& opt, BuildResult* r) : opt_(opt), r_(*r) {}
  void say(const std::string& line) const {
    if (opt_.progress) opt_.progress(line);
  }
  // Records the stage's time since t0; returns " (x.xxx s)" for its progress line.
  std::string done(const std::string& stage, std::chrono::steady_clock::time_point t0) const {
    r_.timings.push_back({stage, seconds_since(t0)});
    char buf[64];
    std::snprintf(buf, sizeof buf, " (%.3f s)", r_.timings.back().seconds);
    return buf;
  }

 private:
  const BuildOptions& opt_;
  BuildResult& r_;
};

// What can be checked before the expensive stages: enough scans for the requested q, the reference label.
// Returns the reference's index.
int check_scans(const std::vector<LabelledScan>& scans, const BuildOptions& opt) {
  const int d = static_cast<int>(scans.size());
  const int q_requested = opt.sparse.variance > 0 ? 0 : opt.sparse.modes;
  if (q_requested > 0 && d < q_requested + 1)
    throw OptionError("modes", "build: " + std::to_string(d) + " viseme scan" + (d == 1 ? "" : "s") +
                                   " cannot determine a dense mean and " + std::to_string(q_requested) +
                                   " dense modes: need at least " + std::to_string(q_requested + 1) +
                                   " (q + 1); give more scans or fewer modes");
  for (int i = 0; i < d; ++i)
    if (scans[i].label == opt.reference) return i;
  std::string have;
  for (const auto& s : scans) have += (have.empty() ? "" : ", ") + s.label;
  throw OptionError("reference", "build: no scan labelled '" + opt.reference + "' for the reference viseme (scans: " +
                                     have + ")");
}

// Stage 2: the sparse mesh, from the user's file (oriented like the automatic one: counter-clockwise seen
// from the front) or computed.
SparseTriangulationResult sparse_triangulation(const SparseModel& model, const BuildOptions& opt) {
  if (opt.triangulation_file.empty()) return triangulate_sparse_model(model, opt.triangulation);
  SparseTriangulationResult t;
  t.triangles = read_triangulation_file(opt.triangulation_file, model.labels);
  const SparseTriangulationResult automatic = triangulate_sparse_model(model, opt.triangulation);
  t.frontal_axis = automatic.frontal_axis;
  const Eigen::MatrixX3d mean = model.shape(Eigen::VectorXd::Zero(model.mode_count()));
  for (int f = 0; f < t.triangles.rows(); ++f) {
    auto tri = t.triangles.row(f);
    const Eigen::Vector3d a = mean.row(tri(0)), b = mean.row(tri(1)), c = mean.row(tri(2));
    if ((b - a).cross(c - a).dot(automatic.frontal_axis) < 0) std::swap(tri(1), tri(2));
  }
  return t;
}

double median_scale_of_good_fits(const std::vector<ScanFitResult>& fits) {
  std::vector<double> scales;
  for (const ScanFitResult& f : fits)
    if (f.ok) scales.push_back(f.scale);
  if (scales.empty()) return 0;
  std::nth_element(scales.begin(), scales.begin() + static_cast<std::ptrdiff_t>(scales.size() / 2), scales.end());
  return scales[scales.size() / 2];
}

// The fit of scan i at the fixed scale s: in mm (positions ÷ s), s put back into the transform (y = s R x + t);
// from `initial` (a pose of that scan at any scale) when given.
ScanFitResult fit_at_scale(const SparseModel& model, const LabelledScan& scan, double s, ScanFitOptions options,
                           const ScanFitResult* initial) {
  const RowMatrixX3f in_mm = scan.mesh.positions / static_cast<float>(s);
  const MeshSurface surface(in_mm, scan.mesh.triangles);
  options.estimate_scale = false;
  if (initial) options.initial = ScanPose{initial->rotation, initial->translation / s, 1.0, initial->alpha};
  ScanFitResult fit = fit_sparse_model_to_scan(model, surface, options);
  fit.translation *= s;
  fit.scale = s;
  return fit;
}

// With the scale free (scanner units other than mm), the scans are fitted at one common scale (they come
// from one scanner): a scale fitted per scan trades against α (measured with the sample's scans in metres:
// per-scan scales up to 1.5 % off, the moving region's error 4.76x its floor against 4.06x for the same scans
// in mm). The common scale is the median of the per-scan scales, taken twice: over the first fits that
// succeeded (some fall into a wrong basin at a wrong scale), then, once every scan is fitted at that scale,
// over free-scale refits from those poses (all in the right basin now: measured 0.45 % → 0.1 % off). Then
// every scan is fitted at it from its last pose. Returns false when no first fit succeeded.
bool refit_at_common_scale(const SparseModel& model, const std::vector<LabelledScan>& scans, const BuildOptions& opt,
                           BuildResult* r) {
  const int d = static_cast<int>(scans.size());
  std::vector<ScanFitResult> fits(d);
  for (int i = 0; i < d; ++i) fits[i] = r->visemes[i].fit;
  const double first = median_scale_of_good_fits(fits);
  if (!(first > 0)) return false;
  parallel_for(d, opt.threads, [&](int i) { r->visemes[i].fit = fit_at_scale(model, scans[i], first, opt.fit, nullptr); });
  parallel_for(d, opt.threads, [&](int i) {  // free scale, from the pose at the first common scale
    const ScanFitResult& f = r->visemes[i].fit;
    ScanFitOptions o = opt.fit;
    o.initial = ScanPose{f.rotation, f.translation, f.scale, f.alpha};
    const MeshSurface surface(scans[i].mesh.positions, scans[i].mesh.triangles);
    fits[i] = fit_sparse_model_to_scan(model, surface, o);
  });
  const double common = median_scale_of_good_fits(fits);
  if (!(common > 0)) return true;
  parallel_for(d, opt.threads, [&](int i) {
    const ScanFitResult last = r->visemes[i].fit;
    r->visemes[i].fit = fit_at_scale(model, scans[i], common, opt.fit, &last);
  });
  return true;
}

// Stage 3 (§4.2): the sparse model fitted to each scan (rigid transform + α by ICP), scans in parallel;
// a scan the model does not fit is an error naming it. Fills r.visemes; returns the scans' surfaces.
std::vector<std::unique_ptr<MeshSurface>> fit_scans(const SparseModel& model, const std::vector<LabelledScan>& scans,
                                                    const BuildOptions& opt, BuildResult* r) {
  const int d = static_cast<int>(scans.size());
  std::vector<std::unique_ptr<MeshSurface>> surfaces(d);
  r->visemes.resize(d);
  // With the scale free, the first fits go without the fallback rotations: over 9 coarse scales they cost
  // 20x (the sample's scans in metres: 34 s against 1.7 s), and the refit at the common scale has them.
  ScanFitOptions first = opt.fit;
  if (opt.fit.estimate_scale) first.fallback_rotations = false;
  parallel_for(d, opt.threads, [&](int i) {
    surfaces[i] = std::make_unique<MeshSurface>(scans[i].mesh.positions, scans[i].mesh.triangles);
    VisemeBuildInfo& v = r->visemes[i];
    v.label = scans[i].label;
    v.file = scans[i].file;
    v.vertices = scans[i].mesh.vertex_count();
    v.triangles = scans[i].mesh.triangle_count();
    v.fit = fit_sparse_model_to_scan(model, *surfaces[i], first);
  });
  if (opt.fit.estimate_scale && !refit_at_common_scale(model, scans, opt, r))
    parallel_for(d, opt.threads, [&](int i) { r->visemes[i].fit = fit_sparse_model_to_scan(model, *surfaces[i], opt.fit); });
  for (const auto& v : r->visemes)
    if (!v.fit.ok) {
      char buf[256];
      std::snprintf(buf, sizeof buf,
                    "the sparse model does not fit this scan: inlier RMS %.2f mm (limit %.2f), %.0f %% of the markers "
                    "on the surface (need %.0f %%); is it a scan of the captured face?",
                    v.fit.rms, opt.fit.max_rms, 100 * v.fit.inlier_fraction, 100 * opt.fit.min_inlier_fraction);
      throw file_error((v.file.empty() ? v.label : v.file.string()), "", buf);
    }
  return surfaces;
}

// Stage 4, first half: every scan in the head frame, x = (R^T (y − t)) / s through its fit (y = sRx + t).
std::vector<RowMatrixX3f> register_scans(const std::vector<LabelledScan>& scans, const BuildResult& r, int threads) {
  const int d = static_cast<int>(scans.size());
  std::vector<RowMatrixX3f> registered(d);
  parallel_for(d, threads, [&](int i) {
    const ScanFitResult& f = r.visemes[i].fit;
    const Eigen::Matrix3d A = f.rotation.transpose() / f.scale;
    const Eigen::Vector3d b = -A * f.translation;
    const RowMatrixX3f& p = scans[i].mesh.positions;
    registered[i].resize(p.rows(), 3);
    for (Eigen::Index v = 0; v < p.rows(); ++v)
      registered[i].row(v) = (A * p.row(v).cast<double>().transpose() + b).cast<float>().transpose();
  });
  return registered;
}

// Stage 5's options (densify.h): the user's, with the per-viseme weights (median ICP RMS / RMS_i)², at most
// 1 (a viseme's registered points are as good as its fit), and the prior of the dense modes: the sparse modes
// at each vertex's facet coordinates.
DensifyOptions densify_options(const BuildResult& r, const BuildOptions& opt) {
  DensifyOptions dopt = opt.densify;
  if (opt.weight_visemes_by_fit && dopt.viseme_weights.empty()) {
    std::vector<double> rms;
    for (const auto& v : r.visemes) rms.push_back(v.fit.rms);
    const double typical = percentile(rms, 0.5);
    for (const auto& v : r.visemes)
      dopt.viseme_weights.push_back(std::min(1.0, std::pow(typical / std::max(v.fit.rms, 1e-6), 2)));
  }
  if (dopt.prior_modes.size() == 0) {
    const SparseModel& model = r.sparse.model;
    dopt.prior_modes = Eigen::MatrixXd::Zero(3 * r.reference_head.rows(), model.mode_count());
    for (size_t v = 0; v < r.matched.coordinates.size(); ++v) {
      const FacetCoordinates& c = r.matched.coordinates[v];
      if (c.facet < 0) continue;
      const double w[3] = {c.alpha, c.beta, 1 - c.alpha - c.beta};
      for (int j = 0; j < 3; ++j)
        dopt.prior_modes.middleRows(3 * v, 3) += w[j] * model.modes.middleRows(3 * model.triangles(c.facet, j), 3);
    }
  }
  return dopt;
}

// Viseme j's entries for the held-out models: those the final densification used (outliers dropped, the
// transfer's refused crossings taken back where a vertex needed them), less
// the second pass's entries for the skin past the first model's solved region (first_model_entries.h):
// they came from a model that had seen every viseme, the held-out one too, and they would double the
// vertices solved here (on the sample 5713 → 10 379, the stage's time 0.24 → 0.45 s). The lip band's
// second-pass entries stay: they are the band's only entries besides the reference's, so the band would
// not be held out at all without them (with them it is not strictly held out either).
std::vector<std::uint8_t> held_out_presence(const BuildResult& r, int j) {
  std::vector<std::uint8_t> present = r.dense.present[j];
  for (size_t v = 0; v < present.size(); ++v)
    present[v] = present[v] && (r.transferred[j][v] || r.dense.restored[j][v] || r.matched.inner_lip[v]);
  return present;
}

// Stage 6: each viseme predicted from its own sparse fit through dense modes built without it (eq. 3 over
// the other d − 1), scored point-to-surface against its scan. Fills loo_median / loo_p95 of r.visemes, and
// r.held_out with the predictions (what a truth comparison measures, truth_comparison.h).
void leave_one_viseme_out(const Eigen::MatrixXd& alpha, const RowMatrixX3i& ref_tris,
                          const std::vector<std::unique_ptr<MeshSurface>>& surfaces, int threads, BuildResult* r) {
  const int d = static_cast<int>(alpha.rows()), q = static_cast<int>(alpha.cols());
  DensifyOptions lo = r->densify_options;
  lo.extension_length_mm = 0;  // the solved vertices are what is measured
  // The outliers were found with every viseme; the held-out models reuse that cleaned presence (a
  // held-out viseme is not scored against entries the full build already discarded as mis-transfers).
  lo.reject_outliers = false;
  lo.diagnostics = false;
  // Nor do they smooth their folds (unfold.h): on the sample that moved their correspondence error over
  // the moving region by 1.5 % (0.739 mm without, 0.728 with) for 40 % more time in this stage; the held-out
  // error is a little pessimistic for it.
  lo.unfold.rounds = 0;
  if (d - 1 < q + 1) return;
  r->held_out.assign(static_cast<size_t>(d), HeldOutShape{});
  parallel_for(d, threads, [&](int i) {
    MatchedVisemes m;
    Eigen::MatrixXd a(d - 1, q);
    DensifyOptions held_opt = lo;
    held_opt.viseme_weights.clear();
    for (int j = 0; j < d; ++j)
      if (j != i && !lo.viseme_weights.empty()) held_opt.viseme_weights.push_back(lo.viseme_weights[j]);
    for (int j = 0, k = 0; j < d; ++j) {
      if (j == i) continue;
      m.positions.push_back(r->matched.positions[j]);
      m.present.push_back(held_out_presence(*r, j));
      a.row(k++) = alpha.row(j);
    }
    const DensifyResult held = densify(m, a, r->reference_head, ref_tris, held_opt);
    const Eigen::MatrixX3d pred = dense_shape(held, alpha.row(i).transpose());
    Eigen::MatrixX3d pts(held.solved_count, 3);
    for (Eigen::Index v = 0, k = 0; v < pred.rows(); ++v)
      if (held.solved[v]) pts.row(k++) = pred.row(v);
    const std::vector<double> dist = distances_to_scan(pts, *surfaces[i], r->visemes[i].fit);
    r->visemes[i].loo_median = percentile(dist, 0.5);
    r->visemes[i].loo_p95 = percentile(dist, 0.95);
    r->held_out[static_cast<size_t>(i)] = {pred, held.solved};
  });
}

// Stage 7: the DenseModel: the reference's topology, UVs and texture; the dense mean and modes; normals
// and their per-mode deltas.
DenseModel assemble_dense_model(const BuildResult& r, const Mesh& ref, int threads) {
  const SparseModel& model = r.sparse.model;
  const int q = model.mode_count();
  DenseModel dm;
  dm.mean.positions = r.dense.mean.cast<float>();
  dm.mean.triangles = ref.triangles;
  dm.mean.uvs = ref.uvs;
  dm.mean.corner_uvs = ref.corner_uvs;
  dm.mean.texture = ref.texture;
  dm.mean.texture_name = ref.texture_name;
  dm.mean.normals = vertex_normals(dm.mean.positions, dm.mean.triangles);
  dm.position_modes = r.dense.modes.cast<float>();
  dm.normal_modes = secant_normal_modes(dm.mean.positions, dm.mean.triangles, dm.position_modes, model.sigma, threads);
  for (int k = 0; k < q; ++k) dm.mode_names.push_back("mode" + std::to_string(k + 1));
  dm.sigma = model.sigma;
  dm.explained_variance = model.explained_variance;
  for (const auto& v : r.visemes) dm.visemes.emplace_back(v.label, v.fit.alpha);
  dm.sparse = model;
  dm.units = "mm";
  return dm;
}

// Stage 8: does the model close the lips where the scans do? Each viseme rebuilt and its scan, from the front.
MouthOpeningResult mouth_openings(const BuildResult& r, const Eigen::MatrixXd& alpha,
                                  const std::vector<RowMatrixX3f>& registered, const std::vector<LabelledScan>& scans,
                                  const BuildOptions& opt) {
  const int d = static_cast<int>(scans.size());
  std::vector<OpeningViseme> views(d);
  for (int i = 0; i < d; ++i) {
    views[i].label = r.visemes[i].label;
    views[i].model_shape = dense_shape(r.dense, alpha.row(i).transpose());
    views[i].scan_positions = &registered[i];
    views[i].scan_triangles = &scans[i].mesh.triangles;
  }
  const Eigen::Vector3d mouth = most_moving_centroid(r.dense.mean, r.dense.modes, r.sparse.model.sigma);
  MouthOpeningOptions mopt;
  mopt.keep_images = opt.mouth_opening_images;
  return measure_mouth_openings(views, r.reference, scans[r.reference].mesh.triangles, front_view_frame(r), mouth, mopt);
}

// Stage 3b: the painted markers each textured scan shows (marker_dots.h), in the head frame through its
// fit; where enough of them match the model's markers, the scan's α and the sparse mesh the transfer starts
// from are the dots' (marker_dot_fit.h). Scans without a texture keep their surface fit.
void fit_to_marker_dots(const SparseModel& model, const std::vector<LabelledScan>& scans, const BuildOptions& opt,
                        BuildResult* r) {
  parallel_for(static_cast<int>(scans.size()), opt.threads, [&](int i) {
    VisemeBuildInfo& v = r->visemes[i];
    const MarkerDots dots = detect_marker_dots(scans[i].mesh, v.fit.scale, opt.dots);
    Eigen::MatrixX3d head(dots.points.rows(), 3);
    for (Eigen::Index k = 0; k < head.rows(); ++k) head.row(k) = v.fit.to_head(dots.points.row(k).transpose()).transpose();
    v.dots_found = static_cast<int>(head.rows());
    v.dot_fit = fit_sparse_model_to_dots(model, head, v.fit.alpha, opt.dot_fit);
    v.fit.alpha = v.dot_fit.alpha;
  });
  // Dots that parse but do not fit: a texture of another capture, or one shifted against its geometry.
  const int N = model.marker_count();
  for (size_t i = 0; i < scans.size(); ++i) {
    const VisemeBuildInfo& v = r->visemes[i];
    const std::string name = scans[i].file.empty() ? scans[i].label : scans[i].file.string();
    char buf[320];
    if (!v.dot_fit.used && v.dots_found >= opt.dot_fit.min_matched_fraction * N) {
      std::snprintf(buf, sizeof buf,
                    "%s: %d painted dots found in its texture, but only %d lie within %.1f mm of the markers the "
                    "model predicts there; its surface fit is kept (is the texture this scan's, and registered to it?)",
                    name.c_str(), v.dots_found, v.dot_fit.matched, opt.dot_fit.match_radius_mm);
      r->warnings.push_back(buf);
    } else if (v.dot_fit.used && v.dot_fit.rms_mm > opt.dot_fit.warn_rms_mm) {
      std::snprintf(buf, sizeof buf,
                    "%s: its painted dots lie %.2f mm RMS from the model's best fit to them (more than %.1f mm): "
                    "is the texture registered to the scan?",
                    name.c_str(), v.dot_fit.rms_mm, opt.dot_fit.warn_rms_mm);
      r->warnings.push_back(buf);
    }
  }
}

// The progress lines of stages 3–8.
std::string fits_line(const BuildResult& r) {
  double worst = 0;
  for (const auto& v : r.visemes) worst = std::max(worst, v.fit.rms);
  char buf[96];
  std::snprintf(buf, sizeof buf, "fits: %d scans, worst inlier RMS %.3f mm", static_cast<int>(r.visemes.size()), worst);
  return buf;
}

std::string dots_line(const BuildResult& r) {
  int used = 0, fewest = -1;
  for (size_t i = 0; i < r.visemes.size(); ++i) {
    used += r.visemes[i].dot_fit.used;
    if (fewest < 0 || r.visemes[i].dot_fit.matched < r.visemes[fewest].dot_fit.matched) fewest = static_cast<int>(i);
  }
  if (used == 0) {
    int found = 0;
    for (const VisemeBuildInfo& v : r.visemes) found += v.dots_found > 0;
    return found == 0 ? "marker dots: none used, no scan's texture shows white dots (or no scan has a texture): the "
                        "surface fits stand"
                      : "marker dots: none used, the dots found on " + std::to_string(found) +
                            " scans do not match the markers (warnings below): the surface fits stand";
  }
  const VisemeBuildInfo& f = r.visemes[fewest];
  char buf[200];
  std::snprintf(buf, sizeof buf, "marker dots: α from the painted dots on %d of %zu scans, fewest matched %d of %d (%s)",
                used, r.visemes.size(), f.dot_fit.matched, r.sparse.model.marker_count(), f.label.c_str());
  return buf;
}

// Each viseme's hit rate and share of refused hits (normal_transfer.h), over the same covered vertices, and
// how far its kept hits slid.
void record_transfer_rates(BuildResult* r) {
  const int counted = std::max(1, r->matched.covered - r->matched.inner_lip_count);
  for (size_t i = 0; i < r->visemes.size(); ++i) {
    const auto& refused = r->matched.refused[i];
    r->visemes[i].hit_rate = r->matched.hit_rate[i];
    r->visemes[i].refused = static_cast<double>(std::count(refused.begin(), refused.end(), 1)) / counted;
    r->visemes[i].slide_rms_mm = r->matched.slide_rms_mm[i];
  }
}

std::string transfer_line(const BuildResult& r) {
  double worst = 1;
  for (size_t i = 0; i < r.matched.hit_rate.size(); ++i)
    if (static_cast<int>(i) != r.reference) worst = std::min(worst, r.matched.hit_rate[i]);
  double most_refused = 0, farthest_slide = 0;
  for (const VisemeBuildInfo& v : r.visemes) {
    most_refused = std::max(most_refused, v.refused);
    farthest_slide = std::max(farthest_slide, v.slide_rms_mm);
  }
  char buf[448];
  std::snprintf(buf, sizeof buf,
                "transfer: %d of %d reference vertices covered (%d on the mouth rim by an extrapolated facet), "
                "lowest hit rate %.1f %%, at most %.1f %% of a viseme's hits refused (the scan's normal "
                "disagreed), the kept ones slid towards the expected normal by at most %.2f mm RMS a viseme; "
                "the lip band %.1f mm wide (the mouth %.1f mm)",
                r.matched.covered, static_cast<int>(r.reference_head.rows()), r.matched.extrapolated, 100 * worst,
                100 * most_refused, farthest_slide, r.matched.lip_band_mm, r.matched.mouth_width_mm);
  return buf;
}

// ", N of them left out (…)" when drop_uncorrelated took some out of the second pass's entries.
std::string left_out_text(const TextureSlideResult& t) {
  long n = 0;
  for (long c : t.left_out) n += c;
  return n > 0
             ? ", " + std::to_string(n) + " of them left out (their texture matches the reference's nowhere)"
             : std::string();
}

std::string texture_slide_line(const BuildResult& r) {
  const TextureSlideResult& t = r.texture_slide;
  long kept = 0, entries = 0, left_out = 0;
  double sq = 0, before = 0, after = 0;
  int textured = 0, untextured = 0;
  for (size_t j = 0; j < t.kept.size(); ++j) {
    if (static_cast<int>(j) == r.reference) continue;
    for (std::uint8_t p : r.matched.present[j]) entries += p;
    left_out += t.left_out[j];
    entries += t.left_out[j];  // present before they were taken out
    kept += t.kept[j];
    sq += t.slide_rms_mm[j] * t.slide_rms_mm[j] * static_cast<double>(t.kept[j]);
    before += t.median_correlation_before[j];
    after += t.median_correlation_after[j];
    (t.tried[j] > 0 ? textured : untextured) += 1;
  }
  char buf[320];
  std::snprintf(
      buf, sizeof buf,
      "texture slide: %ld of %ld entries (%.0f %%) slid to where the scan's texture matches the reference's, "
      "by %.2f mm RMS; correlation %.2f -> %.2f (mean of the visemes' medians)",
      kept, entries, 100.0 * static_cast<double>(kept) / static_cast<double>(std::max(1L, entries)),
      std::sqrt(sq / static_cast<double>(std::max(1L, kept))), before / std::max(1, textured),
      after / std::max(1, textured));
  std::string line = buf;
  if (left_out > 0)
    line += "; " + std::to_string(left_out) + " left out (their texture matches the reference's nowhere)";
  if (untextured > 0)
    line += "; " + std::to_string(untextured) + " scans with nothing to match (no texture or UVs)";
  return line;
}

std::string densify_line(const DensifyResult& dense) {
  long a = 0, b = 0;
  for (int c : dense.rejected_neighbour) a += c;
  for (int c : dense.rejected_residual) b += c;
  char rejected[160];
  if (dense.residual_threshold_mm > 0)
    std::snprintf(rejected, sizeof rejected,
                  "%ld + %ld transferred points rejected as outliers (neighbourhood > "
                  "%.2f mm, deleted residual > %.2f mm)",
                  a, b, dense.neighbour_threshold_mm, dense.residual_threshold_mm);
  else
    std::snprintf(rejected, sizeof rejected,
                  "%ld transferred points rejected as outliers (neighbourhood > %.2f mm)", a,
                  dense.neighbour_threshold_mm);
  char buf[448];
  std::snprintf(
      buf, sizeof buf,
      "densify: %d vertices solved (%d of the inner lip filled between the rim and the band), %ld refused "
      "hits taken back (their vertices had too few entries), %s, fit residual %.3f mm, %d vertices "
      "ill-determined by the visemes alone (prior)",
      dense.solved_count, dense.inner_lip_filled, dense.restored_refused, rejected,
      dense.residual_history.back(), dense.ill_conditioned);
  std::string line = buf;
  if (dense.unfold.rounds > 0 || dense.unfold_mean.rounds > 0)
    line += ", the modes smoothed where they fold the skin: " + std::to_string(dense.unfold.folded_before) +
            " -> " + std::to_string(dense.unfold.folded_after) +
            " folded triangles over the visemes, the mean's creased " +
            std::to_string(dense.unfold_mean.folded_before) + " -> " +
            std::to_string(dense.unfold_mean.folded_after);
  return line;
}

std::string leave_one_out_line(const BuildResult& r) {
  std::vector<double> med;
  for (const auto& v : r.visemes) med.push_back(v.loo_median);
  char buf[96];
  std::snprintf(buf, sizeof buf, "leave-one-viseme-out: median of medians %.3f mm", percentile(med, 0.5));
  return buf;
}

std::string openings_line(const MouthOpeningResult& openings, const std::string& reference) {
  std::string line = "mouth openings (fraction of /" + reference + "/'s, model vs scan):";
  for (const auto& v : openings.visemes) {
    char buf[64];
    std::snprintf(buf, sizeof buf, " %s %.0f/%.0f %%", v.label.c_str(), 100 * v.model_open, 100 * v.scan_open);
    line += buf;
  }
  if (openings.reference_area_mm2 == 0) line += " (the reference shows no mouth opening)";
  return line;
}

// The scans as the texture slide sees them: in the head frame, with their UVs and textures.
std::vector<TexturedScan> textured_scans(const std::vector<LabelledScan>& scans,
                                         const std::vector<RowMatrixX3f>& registered) {
  std::vector<TexturedScan> textured(scans.size());
  for (size_t i = 0; i < scans.size(); ++i)
    textured[i] = {&registered[i], &scans[i].mesh.triangles, &scans[i].mesh.uvs, &scans[i].mesh.corner_uvs,
                   &scans[i].mesh.texture};
  return textured;
}

// Stage 4b: the transfer's entries slid by the scans' texture (texture_slide.h).
void texture_slide_stage(const TextureSlider& slider, const std::string& reference_name,
                         const BuildOptions& opt, const StageLog& log,
                         std::chrono::steady_clock::time_point t0, BuildResult* r) {
  if (slider.usable()) {
    r->texture_slide = slider.slide(&r->matched, nullptr, opt.threads);
    drop_uncorrelated(opt.texture_slide, &r->texture_slide, &r->matched);
    log.say(texture_slide_line(*r) + log.done("texture slide", t0));
  } else if (opt.texture_slide.enabled) {
    log.say("texture slide: none (the reference scan " + reference_name + " has no texture or no UVs)");
  }
}

// How far each vertex of the model `dense` moves from `rest` (V × 3) at the largest over the visemes' α (V).
std::vector<double> farthest_motion(const DensifyResult& dense, const Eigen::MatrixXd& alpha,
                                    const RowMatrixX3f& rest) {
  std::vector<double> reach(rest.rows(), 0);
  for (Eigen::Index j = 0; j < alpha.rows(); ++j) {
    const Eigen::MatrixX3d shape = dense_shape(dense, alpha.row(j).transpose());
    for (Eigen::Index v = 0; v < rest.rows(); ++v)
      reach[v] = std::max(reach[v], (shape.row(v) - rest.row(v).cast<double>()).norm());
  }
  return reach;
}

// Stage 5b: the lip band's and the uncovered skin's entries from the first model, and eq. 3 again with them
// (first_model_entries.h).
void second_pass_stage(const Eigen::MatrixXd& alpha, const std::vector<TransferViseme>& visemes,
                       const TextureSlider& slider, const RowMatrixX3i& ref_tris, const BuildOptions& opt,
                       const StageLog& log, BuildResult* r) {
  const auto t0 = std::chrono::steady_clock::now();
  FirstModelEntries found = first_model_entries(r->dense, alpha, r->matched, visemes, r->reference, ref_tris,
                                                r->densify_options.prior_modes, opt.first_model_entries, opt.threads);
  r->matched = std::move(found.matched);
  r->densify_options.prior_modes = std::move(found.prior_modes);
  if (slider.usable()) {
    // The new entries only (the transfer's slid already): the lip band's, and the skin's past the solved
    // region where the first model moves it (TextureSlideOptions::second_pass_min_motion_mm).
    const double min_motion = opt.texture_slide.second_pass_min_motion_mm;
    const std::vector<double> reach =
        min_motion > 0 ? farthest_motion(r->dense, alpha, r->reference_head) : std::vector<double>();
    std::vector<std::uint8_t> old(r->matched.inner_lip.size());
    for (size_t v = 0; v < old.size(); ++v)
      old[v] = !r->matched.inner_lip[v] && (r->dense.solved[v] || (min_motion > 0 && reach[v] < min_motion));
    r->second_pass_texture_slide = slider.slide(&r->matched, &old, opt.threads);
    drop_uncorrelated(opt.texture_slide, &r->second_pass_texture_slide, &r->matched);
  }
  r->dense = densify(r->matched, alpha, r->reference_head, ref_tris, r->densify_options);
  r->second_pass_band = found.band;
  r->second_pass_skin = found.past_solved;
  auto counted = [](const char* what, const FirstModelEntryCount& c) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s %ld of %ld entries (%.1f %%, %d vertices)", what, c.entries, c.sought,
                  100.0 * static_cast<double>(c.entries) / static_cast<double>(std::max(1L, c.sought)), c.vertices);
    return std::string(buf);
  };
  log.say("second pass from the first model: " + counted("lip band", found.band) + ", " +
          counted("past the solved region", found.past_solved) + left_out_text(r->second_pass_texture_slide) +
          "; " + densify_line(r->dense) + log.done("second pass", t0));
}

// Stage 7, after the model: how many of its face's triangles each viseme turns over (folded_triangles.h).
void count_folds(const Eigen::MatrixXd& alpha, BuildResult* r) {
  for (size_t i = 0; i < r->visemes.size(); ++i)
    r->visemes[i].folded_triangles =
        folded_triangle_count(r->model.mean.positions, r->model.mean.triangles, r->model.position_modes,
                              alpha.row(Eigen::Index(i)).transpose());
}

// Stage 7a: the painted dots filled with skin in the model's texture (marker_paint_removal.h).
void marker_paint_stage(const BuildOptions& opt, const StageLog& log, BuildResult* r) {
  const auto t0 = std::chrono::steady_clock::now();
  r->paint_removal = remove_marker_paint(&r->model.mean.texture, opt.paint_removal);
  const PaintRemovalResult& p = r->paint_removal;
  log.say("texture: " + std::to_string(p.blobs) + " painted dots filled with the skin around them (" +
          std::to_string(p.texels) + " texels)" +
          (p.kept_blobs ? ", " + std::to_string(p.kept_blobs) + " larger white areas kept" : "") +
          log.done("marker paint", t0));
}

// Stage 7b: the mouth interior, the eyes, the hole patches (issue 14), in the model's own frame (y up,
// looking along +z: what the engine's cameras assume), not the sparse mesh's frontal axis, which leans with
// the markers' spread (13° on the sample): teeth and eyes are placed against the head's vertical.
void head_parts_stage(const BuildOptions& opt, const StageLog& log, BuildResult* r) {
  const auto t0 = std::chrono::steady_clock::now();
  r->parts = add_head_parts(r->model, FrontViewFrame{}, opt.parts);
  for (const std::string& line : r->parts.messages) log.say(line);
  r->warnings.insert(r->warnings.end(), r->parts.warnings.begin(), r->parts.warnings.end());
  log.say(std::to_string(r->model.parts.size()) + " head parts" + log.done("head parts", t0));
}

}  // namespace

// The method's eight stages in order, each a call and its progress line (~100 lines: kept in one piece so
// the stages read as the paper's sequence).
BuildResult build_dense_model(const MarkerSequence& markers, const std::vector<LabelledScan>& scans,
                              const BuildOptions& opt) {
  BuildResult r;
  const StageLog log(opt, &r);
  const int d = static_cast<int>(scans.size());
  r.reference = check_scans(scans, opt);

  // 1. Sparse modes (paper §3).
  auto t0 = std::chrono::steady_clock::now();
  const auto t_start = t0;
  SparseModesOptions sparse_options = opt.sparse;
  sparse_options.threads = opt.threads;  // one thread count for the whole build
  r.sparse = compute_sparse_modes(markers, sparse_options);
  SparseModel& model = r.sparse.model;
  const int q = model.mode_count();
  log.say("sparse modes: " + std::to_string(model.marker_count()) + " markers, " + std::to_string(q) + " modes, " +
          std::to_string(r.sparse.pca.iterations) + " EM iterations (" + r.sparse.pca.stop_message + ")" +
          log.done("sparse modes", t0));
  if (d < q + 1)
    throw Error("build: " + std::to_string(d) + " viseme scans cannot determine a dense mean and " + std::to_string(q) +
                " dense modes: need at least " + std::to_string(q + 1) + " (q + 1)");
  for (const auto& w : r.sparse.warnings) r.warnings.push_back(w);

  // 2. Sparse triangulation.
  t0 = std::chrono::steady_clock::now();
  r.triangulation = sparse_triangulation(model, opt);
  model.triangles = r.triangulation.triangles;
  log.say("sparse triangulation: " + std::to_string(model.triangles.rows()) + " triangles" +
          (opt.triangulation_file.empty()
               ? ", " + std::to_string(r.triangulation.mouth_edges.size()) + " lip-gap edges left open"
               : " from " + opt.triangulation_file.string()) +
          log.done("sparse triangulation", t0));

  // 3. Fit the sparse model to each scan (§4.2).
  t0 = std::chrono::steady_clock::now();
  const std::vector<std::unique_ptr<MeshSurface>> surfaces = fit_scans(model, scans, opt, &r);
  log.say(fits_line(r) + log.done("scan fits", t0));
  for (VisemeBuildInfo& v : r.visemes) v.surface_alpha = v.fit.alpha;
  if (opt.marker_dots) {  // 3b. The painted dots.
    t0 = std::chrono::steady_clock::now();
    fit_to_marker_dots(model, scans, opt, &r);
    log.say(dots_line(r) + log.done("marker dots", t0));
  }

  // 4. Register (head frame) and transfer (§4.2, Fig. 3).
  t0 = std::chrono::steady_clock::now();
  const std::vector<RowMatrixX3f> registered = register_scans(scans, r, opt.threads);
  std::vector<TransferViseme> tv(d);
  for (int i = 0; i < d; ++i) {
    tv[i].sparse = r.visemes[i].dot_fit.used ? r.visemes[i].dot_fit.sparse : model.shape(r.visemes[i].fit.alpha);
    tv[i].positions = &registered[i];
    tv[i].triangles = &scans[i].mesh.triangles;
    tv[i].name = scans[i].file.empty() ? scans[i].label : scans[i].file.string();
  }
  r.matched = transfer_visemes(tv, r.reference, model.triangles, opt.transfer, opt.threads);
  r.transferred = r.matched.present;
  record_transfer_rates(&r);
  r.reference_head = registered[r.reference];
  log.say(transfer_line(r) + log.done("transfer", t0));

  // 4b. The matched points slid to where the scans' texture matches the reference's.
  t0 = std::chrono::steady_clock::now();
  const TextureSlider slider(textured_scans(scans, registered), r.reference, opt.texture_slide, opt.threads);
  texture_slide_stage(slider, tv[r.reference].name, opt, log, t0, &r);

  // 5. Densify (§4.1, eq. 3, with β = α: eq. 4).
  t0 = std::chrono::steady_clock::now();
  Eigen::MatrixXd alpha(d, q);
  for (int i = 0; i < d; ++i) alpha.row(i) = r.visemes[i].fit.alpha.transpose();
  const RowMatrixX3i& ref_tris = scans[r.reference].mesh.triangles;
  r.densify_options = densify_options(r, opt);  // kept in the result as used
  r.dense = densify(r.matched, alpha, r.reference_head, ref_tris, r.densify_options);
  log.say(densify_line(r.dense) + log.done("densify", t0));
  if (opt.second_pass && (r.matched.inner_lip_count > 0 || opt.first_model_entries.past_solved))
    second_pass_stage(alpha, tv, slider, ref_tris, opt, log, &r);

  // 6. Leave-one-viseme-out.
  if (opt.leave_one_out) {
    t0 = std::chrono::steady_clock::now();
    leave_one_viseme_out(alpha, ref_tris, surfaces, opt.threads, &r);
    log.say(leave_one_out_line(r) + log.done("leave-one-out", t0));
  }

  // 7. The DenseModel.
  t0 = std::chrono::steady_clock::now();
  r.model = assemble_dense_model(r, scans[r.reference].mesh, opt.threads);
  count_folds(alpha, &r);
  log.say("model: " + std::to_string(r.model.vertex_count()) + " vertices, " +
          std::to_string(r.model.mean.triangle_count()) + " triangles, " + std::to_string(q) + " morph targets" +
          log.done("model", t0));
  if (opt.remove_marker_paint && !r.model.mean.texture.empty()) marker_paint_stage(opt, log, &r);
  if (opt.head_parts) head_parts_stage(opt, log, &r);

  // 8. The mouth openings, model vs scan (the face alone: the parts behind it are not the scan's).
  if (opt.mouth_openings) {
    t0 = std::chrono::steady_clock::now();
    r.openings = mouth_openings(r, alpha, registered, scans, opt);
    log.say(openings_line(r.openings, opt.reference) + log.done("mouth openings", t0));
  }
  r.timings.push_back({"total", seconds_since(t_start)});
  return r;
}

}  // namespace dh
