// Build reports (see build_report.h).
#include "dense/build_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/format.h"
#include "formats/mesh_io.h"

namespace dh {
namespace {

using nlohmann::json;

json vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

// A line or bar chart 420 × 220 with axes and labels.
std::string chart(const std::string& title, const std::vector<double>& y, const std::vector<std::string>& xlabels,
                  bool bars, const std::string& ylabel, bool log_scale = false) {
  const double W = 420, H = 220, L = 56, R = 10, T = 26, B = 36;
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "' viewBox='0 0 " << W << ' '
    << H << "'><rect width='100%' height='100%' fill='white'/>";
  s << "<text x='" << W / 2 << "' y='16' text-anchor='middle' font-size='13'>" << escape(title) << "</text>";
  if (y.empty()) return s.str() + "<text x='20' y='100'>no data</text></svg>";
  auto tr = [&](double v) { return log_scale ? std::log10(std::max(v, 1e-300)) : v; };
  double lo = tr(y[0]), hi = tr(y[0]);
  for (double v : y) lo = std::min(lo, tr(v)), hi = std::max(hi, tr(v));
  if (bars) lo = std::min(lo, 0.0);
  if (hi - lo < 1e-12) hi = lo + 1;
  const double n = static_cast<double>(y.size());
  auto X = [&](double i) { return L + (W - L - R) * (bars ? (i + 0.5) / n : (n > 1 ? i / (n - 1) : 0.5)); };
  auto Y = [&](double v) { return T + (H - T - B) * (1 - (tr(v) - lo) / (hi - lo)); };
  s << "<line x1='" << L << "' y1='" << H - B << "' x2='" << W - R << "' y2='" << H - B << "' stroke='black'/>";
  s << "<line x1='" << L << "' y1='" << T << "' x2='" << L << "' y2='" << H - B << "' stroke='black'/>";
  for (int k = 0; k <= 4; ++k) {
    const double v = lo + (hi - lo) * k / 4;
    const double yy = T + (H - T - B) * (1 - k / 4.0);
    const double shown = log_scale ? std::pow(10, v) : v;
    s << "<text x='" << L - 4 << "' y='" << yy + 4 << "' text-anchor='end' font-size='10'>"
      << format(std::abs(shown) >= 100 || (std::abs(shown) < 0.01 && shown != 0) ? "%.3g" : "%.3f", shown) << "</text>";
  }
  s << "<text x='12' y='" << (T + H - B) / 2 << "' font-size='10' transform='rotate(-90 12 " << (T + H - B) / 2
    << ")' text-anchor='middle'>" << escape(ylabel) << "</text>";
  if (bars) {
    const double bw = (W - L - R) / n * 0.7;
    for (size_t i = 0; i < y.size(); ++i)
      s << "<rect x='" << X(static_cast<double>(i)) - bw / 2 << "' y='" << std::min(Y(y[i]), Y(0)) << "' width='" << bw
        << "' height='" << std::abs(Y(0) - Y(y[i])) << "' fill='#4a7ab7'><title>" << escape(xlabels[i]) << ": "
        << format("%.4g", y[i]) << "</title></rect>";
  } else {
    s << "<polyline fill='none' stroke='#c0392b' stroke-width='1.5' points='";
    for (size_t i = 0; i < y.size(); ++i) s << X(static_cast<double>(i)) << ',' << Y(y[i]) << ' ';
    s << "'/>";
  }
  const size_t step = std::max<size_t>(1, xlabels.size() / 16);
  for (size_t i = 0; i < xlabels.size(); i += step)
    s << "<text x='" << X(static_cast<double>(i)) << "' y='" << H - B + 14 << "' text-anchor='middle' font-size='10'>"
      << escape(xlabels[i]) << "</text>";
  s << "</svg>";
  return s.str();
}

// Markers in the frontal view (the triangulation's frontal axis), coloured by observation rate.
std::string marker_view(const BuildResult& r) {
  const SparseModel& m = r.sparse.model;
  const double W = 420, H = 460;
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "' viewBox='0 0 " << W << ' '
    << H << "'><rect width='100%' height='100%' fill='white'/>";
  s << "<text x='" << W / 2 << "' y='16' text-anchor='middle' font-size='13'>Markers (frontal view), colour = "
       "observation rate</text>";
  if (m.marker_count() == 0) return s.str() + "</svg>";
  const Eigen::MatrixX3d x = m.shape(Eigen::VectorXd::Zero(m.mode_count()));
  Eigen::Vector3d f = r.triangulation.frontal_axis;
  if (!(f.norm() > 0.5)) f = Eigen::Vector3d::UnitZ();
  // Screen axes: 'up' = the head frame's y made orthogonal to the frontal axis (ICT-like frames keep y up).
  Eigen::Vector3d up = Eigen::Vector3d::UnitY() - f * f.y();
  if (up.norm() < 1e-3) up = Eigen::Vector3d::UnitZ() - f * f.z();
  up.normalize();
  const Eigen::Vector3d right = up.cross(f).normalized();
  Eigen::MatrixX2d p(x.rows(), 2);
  for (int i = 0; i < x.rows(); ++i) p.row(i) << x.row(i).dot(right), x.row(i).dot(up);
  const Eigen::RowVector2d lo = p.colwise().minCoeff(), hi = p.colwise().maxCoeff();
  const double scale = std::min((W - 40) / std::max(1e-9, hi.x() - lo.x()), (H - 90) / std::max(1e-9, hi.y() - lo.y()));
  auto X = [&](double v) { return 20 + (v - lo.x()) * scale; };
  auto Y = [&](double v) { return 30 + (hi.y() - v) * scale; };
  for (int t = 0; t < m.triangles.rows(); ++t) {
    s << "<polygon fill='none' stroke='#ccc' stroke-width='0.6' points='";
    for (int k = 0; k < 3; ++k) s << X(p(m.triangles(t, k), 0)) << ',' << Y(p(m.triangles(t, k), 1)) << ' ';
    s << "'/>";
  }
  auto colour = [](double rate) {  // red (rarely seen) → yellow → green (always)
    const double c = std::clamp(rate, 0.0, 1.0);
    const int red = static_cast<int>(255 * std::min(1.0, 2 * (1 - c)));
    const int green = static_cast<int>(200 * std::min(1.0, 2 * c));
    char buf[16];
    std::snprintf(buf, sizeof buf, "#%02x%02x30", red, green);
    return std::string(buf);
  };
  for (int i = 0; i < x.rows(); ++i) {
    const double rate = i < m.observation_rate.size() ? m.observation_rate[i] : 1.0;
    s << "<circle cx='" << X(p(i, 0)) << "' cy='" << Y(p(i, 1)) << "' r='3.2' fill='" << colour(rate)
      << "' stroke='black' stroke-width='0.3'><title>" << escape(m.labels[i]) << ": " << format("%.1f", 100 * rate)
      << " %</title></circle>";
  }
  const double ly = H - 30;
  for (int k = 0; k <= 10; ++k)
    s << "<rect x='" << 60 + k * 28 << "' y='" << ly << "' width='28' height='10' fill='" << colour(k / 10.0) << "'/>";
  s << "<text x='60' y='" << ly + 24 << "' font-size='10'>0 %</text><text x='" << 60 + 11 * 28
    << "' y='" << ly + 24 << "' font-size='10' text-anchor='end'>100 % of frames</text></svg>";
  return s.str();
}

}  // namespace

std::string base64(const std::vector<std::uint8_t>& bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t n = (std::uint32_t{bytes[i]} << 16) | (i + 1 < bytes.size() ? bytes[i + 1] << 8 : 0) |
                            (i + 2 < bytes.size() ? bytes[i + 2] : 0);
    out += digits[n >> 18 & 63];
    out += digits[n >> 12 & 63];
    out += i + 1 < bytes.size() ? digits[n >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? digits[n & 63] : '=';
  }
  return out;
}

std::string inline_png(const Image& image, const std::string& alt) {
  if (image.empty()) return "";
  return "<img alt='" + escape(alt) + "' src='data:image/png;base64," + base64(encode_png(image)) + "'>";
}

// Every viseme rebuilt through the model beside its scan, from the front, with the share of the reference's
// mouth opening left in each: lips that do not close show at a glance.
std::string mouth_openings_section(const BuildResult& r) {
  if (r.openings.visemes.empty()) return "";
  std::ostringstream h;
  h << "<h2>Visemes rebuilt through the model (left) beside their scans (right)</h2><p>Front views (CPU, "
       "orthographic). The figure under each pair is the share of the reference viseme's mouth opening that is "
       "still open, model / scan: a closed-lip viseme (/m/) should read 0 % / 0 %.</p><div style='display:flex;"
       "flex-wrap:wrap'>";
  for (const auto& v : r.openings.visemes)
    h << "<figure style='margin:6px'>" << inline_png(v.model_view, v.label + " model")
      << inline_png(v.scan_view, v.label + " scan") << "<figcaption>" << escape(v.label) << ": "
      << format("%.0f %%", 100 * v.model_open) << " / " << format("%.0f %%", 100 * v.scan_open) << "</figcaption></figure>";
  h << "</div>";
  return h.str();
}

namespace {

// report.json's sections (build_report_json).
json sparse_json(const BuildResult& r) {
  const SparseModel& m = r.sparse.model;
  json sp;
  sp["markers"] = m.marker_count();
  sp["modes"] = m.mode_count();
  sp["labels"] = m.labels;
  sp["sigma_mm"] = vec(m.sigma);
  sp["explained_variance"] = vec(m.explained_variance);
  sp["observation_rate"] = vec(m.observation_rate);
  sp["always_observed"] = m.always_observed;
  sp["input_frames"] = r.sparse.input_frames;
  sp["used_frames"] = r.sparse.pca_frames.size();
  sp["excluded_frames"] = r.sparse.excluded_frames.size();
  sp["dropped_markers"] = r.sparse.dropped_markers;
  sp["head_residual_median_mm"] = r.sparse.head.residual_median_mm;
  sp["head_residual_max_mm"] = r.sparse.head.residual_max_mm;
  sp["em_iterations"] = r.sparse.pca.iterations;
  sp["em_stop_reason"] = to_string(r.sparse.pca.stop_reason);
  sp["em_stop_message"] = r.sparse.pca.stop_message;
  sp["initialisation"] = to_string(r.sparse.pca.initialisation);
  json log = json::array();
  for (const auto& it : r.sparse.pca.log)
    log.push_back({{"iteration", it.iteration}, {"objective_mm2", it.objective}, {"rms_mm", it.rms_mm},
                   {"relative_decrease", it.relative_decrease}});
  sp["em_log"] = log;
  return sp;
}

json triangulation_json(const BuildResult& r) {
  const SparseModel& m = r.sparse.model;
  json tri;
  tri["triangles"] = r.triangulation.triangles.rows();
  tri["frontal_axis"] = {r.triangulation.frontal_axis.x(), r.triangulation.frontal_axis.y(),
                         r.triangulation.frontal_axis.z()};
  json gaps = json::array();
  for (const auto& [a, b] : r.triangulation.mouth_edges) gaps.push_back({m.labels[a], m.labels[b]});
  tri["lip_gap_edges"] = gaps;
  tri["removed_mouth"] = r.triangulation.removed_mouth;
  tri["removed_border"] = r.triangulation.removed_border;
  return tri;
}

// One viseme's entries slid by their texture (texture_slide.h), the transfer's and the second pass's: how
// many were looked at, slid and left out (they correlated nowhere), how far they slid, and how well their
// patches correlated before and after (medians).
json texture_slide_json(const BuildResult& r, size_t j) {
  long looked = 0, slid = 0, left_out = 0;
  double sq = 0;
  for (const TextureSlideResult* t : {&r.texture_slide, &r.second_pass_texture_slide}) {
    if (j >= t->kept.size()) continue;
    looked += t->tried[j];
    slid += t->kept[j];
    if (j < t->left_out.size()) left_out += t->left_out[j];
    sq += t->slide_rms_mm[j] * t->slide_rms_mm[j] * static_cast<double>(t->kept[j]);
  }
  const bool any = j < r.texture_slide.kept.size();
  return {{"looked_at", looked},
          {"slid", slid},
          {"left_out", left_out},
          {"rms_mm", slid > 0 ? std::sqrt(sq / static_cast<double>(slid)) : 0.0},
          {"correlation_before", any ? r.texture_slide.median_correlation_before[j] : 0.0},
          {"correlation_after", any ? r.texture_slide.median_correlation_after[j] : 0.0}};
}

json visemes_json(const BuildResult& r) {
  json vis = json::array();
  for (size_t j = 0; j < r.visemes.size(); ++j) {
    const VisemeBuildInfo& v = r.visemes[j];
    const auto& f = v.fit;
    const Eigen::AngleAxisd aa(f.rotation);
    vis.push_back({{"label", v.label},
                   {"file", v.file.string()},
                   {"vertices", v.vertices},
                   {"triangles", v.triangles},
                   {"alpha", vec(f.alpha)},
                   {"rotation",
                    {{f.rotation(0, 0), f.rotation(0, 1), f.rotation(0, 2)},
                     {f.rotation(1, 0), f.rotation(1, 1), f.rotation(1, 2)},
                     {f.rotation(2, 0), f.rotation(2, 1), f.rotation(2, 2)}}},
                   {"translation", {f.translation.x(), f.translation.y(), f.translation.z()}},
                   {"scale", f.scale},
                   {"icp_rms_mm", f.rms},
                   {"inlier_fraction", f.inlier_fraction},
                   {"iterations", f.iterations},
                   {"stop_reason", f.stop_reason},
                   {"coarse_candidate", f.candidate},
                   {"marker_dots",
                    {{"found", v.dots_found},
                     {"matched", v.dot_fit.matched},
                     {"used", v.dot_fit.used},
                     {"rms_mm", v.dot_fit.rms_mm},
                     {"passes", v.dot_fit.passes},
                     {"stop_reason", v.dot_fit.stop_reason},
                     {"surface_fit_alpha", vec(v.surface_alpha)}}},
                   {"transfer_hit_rate", v.hit_rate},
                   {"transfer_refused", v.refused},
                   {"transfer_slide_rms_mm", v.slide_rms_mm},
                   {"texture_slide", texture_slide_json(r, j)},
                   {"folded_triangles", v.folded_triangles},
                   {"leave_one_out_median_mm", v.loo_median >= 0 ? json(v.loo_median) : json(nullptr)},
                   {"leave_one_out_p95_mm", v.loo_median >= 0 ? json(v.loo_p95) : json(nullptr)}});
  }
  return vis;
}

json dense_json(const BuildResult& r) {
  json dn;
  dn["vertices"] = r.model.vertex_count();
  dn["covered"] = r.matched.covered;
  dn["solved"] = r.dense.solved_count;
  dn["fit_residual_mm"] = r.dense.residual_history;
  std::vector<int> hist(r.visemes.size() + 1, 0);
  for (int c : r.dense.viseme_count) ++hist[std::min<size_t>(static_cast<size_t>(c), hist.size() - 1)];
  dn["viseme_count_histogram"] = hist;
  dn["viseme_count"] = r.dense.viseme_count;
  // Entries (viseme, vertex) the outlier tests dropped before the final solve (densify.h), per viseme.
  json rej = json::object();
  for (size_t i = 0; i < r.visemes.size(); ++i) {
    const int a = i < r.dense.rejected_neighbour.size() ? r.dense.rejected_neighbour[i] : 0;
    const int b = i < r.dense.rejected_residual.size() ? r.dense.rejected_residual[i] : 0;
    rej[r.visemes[i].label] = {{"neighbour", a}, {"residual", b}};
  }
  dn["rejected"] = rej;
  // The transfer's hits refused by the normal agreement test and taken back where a vertex needed them.
  dn["refused_hits_restored"] = r.dense.restored_refused;
  dn["neighbour_threshold_mm"] = r.dense.neighbour_threshold_mm;
  dn["residual_threshold_mm"] = r.dense.residual_threshold_mm > 0 ? json(r.dense.residual_threshold_mm)
                                                                  : json(nullptr);  // null: not tested
  dn["mode_roughness_mm"] = r.dense.mode_roughness_mm;
  // The modes smoothed where the visemes' α fold the skin, and the mean where its triangles show their
  // backs (unfold.h): the solved face's folded triangles summed over the visemes, and the mean's creased
  // triangles, before and after.
  auto unfold_json = [](const UnfoldResult& u) {
    return json{{"folded_before", u.folded_before},
                {"folded_after", u.folded_after},
                {"rounds", u.rounds},
                {"vertex_updates", u.smoothed},
                {"stop_reason", u.stop_reason}};
  };
  dn["unfold"] = unfold_json(r.dense.unfold);
  dn["unfold_mean"] = unfold_json(r.dense.unfold_mean);
  // The inner lip: its vertices, those filled between the rim and the skin beyond, and its entries found from
  // the first model; the skin past the first model's solved region and its entries (first_model_entries.h;
  // 0 of 0 when the second pass was off).
  dn["lip_band"] = {{"vertices", r.matched.inner_lip_count},
                    {"width_mm", r.matched.lip_band_mm},
                    {"mouth_width_mm", r.matched.mouth_width_mm},
                    {"filled", r.dense.inner_lip_filled},
                    {"entries_from_first_model", r.second_pass_band.entries},
                    {"entries_sought", r.second_pass_band.sought}};
  dn["past_solved"] = {{"vertices", r.second_pass_skin.vertices},
                       {"entries_from_first_model", r.second_pass_skin.entries},
                       {"entries_sought", r.second_pass_skin.sought}};
  return dn;
}

// Mouth opening of each viseme rebuilt through the model and of its scan, as a fraction of the reference's
// opening (mouth_opening.h): 0 = lips closed.
json mouth_openings_json(const BuildResult& r) {
  json op;
  op["reference_area_mm2"] = r.openings.reference_area_mm2;
  op["reference_scan_area_mm2"] = r.openings.reference_scan_area_mm2;
  const ViewBox& b = r.openings.opening_box;
  op["opening_box_mm"] = {b.x_min, b.x_max, b.y_min, b.y_max};
  json per = json::object();
  for (const auto& v : r.openings.visemes) per[v.label] = {{"model", v.model_open}, {"scan", v.scan_open}};
  op["visemes"] = per;
  return op;
}

// What add_head_parts found and built: the openings, the jaw's rigidity, the teeth's placement, the eyes.
json head_parts_json(const BuildResult& r) {
  const HeadPartsResult& p = r.parts;
  json j;
  j["parts"] = json::array();
  for (const ModelPart& part : r.model.parts)
    j["parts"].push_back({{"name", part.name}, {"vertices", part.vertex_count()}, {"triangles", part.mesh.triangle_count()}});
  j["openings"] = {{"mouth", p.openings.mouth >= 0}, {"eyes", p.openings.eyes.size()}, {"holes", p.openings.holes.size()},
                   {"left_open", p.openings.left_open.size()}};
  if (p.jaw) {
    j["jaw"] = {{"chin_vertices", p.jaw->chin_vertices.size()},
                {"rigid_share_per_mode", std::vector<double>(p.jaw->rigid_share.data(), p.jaw->rigid_share.data() + p.jaw->rigid_share.size())}};
  }
  if (p.interior)
    j["teeth"] = {{"opening_width_mm", p.interior->opening_width_mm},
                  {"upper_front_mm", p.interior->upper_front_mm},
                  {"lower_front_mm", p.interior->lower_front_mm},
                  {"lip_vertices_kept_clear", p.interior->lip_vertices}};
  j["eye_centres_mm"] = json::array();
  for (const Eigen::Vector3d& c : p.eye_centres) j["eye_centres_mm"].push_back({c.x(), c.y(), c.z()});
  j["holes_closed"] = p.holes_closed;
  j["messages"] = p.messages;
  return j;
}

json error_summary_json(const ErrorSummary& e) {
  return {{"entries", e.entries}, {"rms_mm", e.rms_mm}, {"p95_mm", e.p95_mm}, {"along_normal_mm", e.normal_mm},
          {"sliding_mm", e.sliding_mm}};
}

json truth_json(const TruthReport& t) {
  const CorrespondenceReport& c = t.correspondence;
  json j = {{"source", t.source},
            {"vertices", c.vertices},
            {"moving_vertices", c.moving_vertices},
            {"all", error_summary_json(c.all)},
            {"moving", error_summary_json(c.moving)},
            {"perfect_transfer_floor_mm", c.transfer_floor_mm},
            {"ratio_to_perfect_transfer_floor", c.transfer_floor_ratio()},
            {"floor_from_true_places_mm", c.floor_mm},
            {"ratio_to_floor_from_true_places", c.floor_ratio()},
            {"moving_normal_angle_deg", c.normal_angle_deg},
            {"perfect_transfer_floor_normal_angle_deg", c.transfer_floor_normal_angle_deg},
            {"worst_viseme", c.worst_viseme},
            {"perfect_transfer_points_off_the_scans", t.off_the_scans},
            {"frame_fit_rms_mm", t.frame_fit_rms_mm}};
  if (c.held_out_moving.entries > 0) j["held_out_moving"] = error_summary_json(c.held_out_moving);
  j["visemes"] = json::array();
  for (const VisemeCorrespondence& v : c.visemes) {
    json e = {{"label", v.label},
              {"all", error_summary_json(v.all)},
              {"moving", error_summary_json(v.moving)},
              {"perfect_transfer_floor_mm", v.transfer_floor_mm},
              {"floor_from_true_places_mm", v.floor_mm},
              {"moving_normal_angle_deg", v.normal_angle_deg},
              {"perfect_transfer_floor_normal_angle_deg", v.transfer_floor_normal_angle_deg}};
    if (v.held_out_moving.entries > 0) e["held_out_moving"] = error_summary_json(v.held_out_moving);
    j["visemes"].push_back(std::move(e));
  }
  return j;
}

// The truth's lines of the summary: the moving region over every viseme, its floors, the held-out models.
std::string truth_summary(const TruthReport& t) {
  const CorrespondenceReport& c = t.correspondence;
  std::string s = format("truth (%s): moving region %d of %d vertices, %.3f mm RMS at the same physical points "
                         "(along the normal %.3f, sliding %.3f, p95 %.3f), %.2fx the perfect-transfer floor (%.3f mm), "
                         "%.2fx the floor from the true places (%.3f mm); worst viseme /%s/\n",
                         t.source.c_str(), c.moving_vertices, c.vertices, c.moving.rms_mm, c.moving.normal_mm,
                         c.moving.sliding_mm, c.moving.p95_mm, c.transfer_floor_ratio(), c.transfer_floor_mm,
                         c.floor_ratio(), c.floor_mm, c.worst_viseme.c_str());
  s += format(
      "truth, the shading: the moving region's triangle normals %.1f deg RMS from the truth's (the "
      "perfect-transfer floor's %.1f deg)\n",
      c.normal_angle_deg, c.transfer_floor_normal_angle_deg);
  if (c.held_out_moving.entries > 0)
    s += format("truth, each viseme left out of its model: %.3f mm RMS over the moving vertices those models solved "
                "(p95 %.3f)\n", c.held_out_moving.rms_mm, c.held_out_moving.p95_mm);
  return s;
}

std::string truth_section(const TruthReport& t) {
  const CorrespondenceReport& c = t.correspondence;
  std::ostringstream h;
  h << "<h2>Against the truth</h2><p>" << escape(t.source)
    << ": every viseme rebuilt through the model against "
    << "the true places of its vertices (the same physical points), over the " << c.moving_vertices << " of "
    << c.vertices
    << " vertices that move more than 2 mm. Floors: eq. 3 from a perfect transfer's points on the "
    << "scans as they are, and from the true places (scans without noise). Normals: the RMS angle between "
       "the "
    << "moving triangles' normals and the truth's, what the shading shows.</p><table><tr><th>viseme</th>"
    << "<th>RMS (mm)</th><th>p95</th><th>along the normal</th><th>sliding</th><th>perfect-transfer floor</th>"
    << "<th>floor from the true places</th><th>left out of the model</th><th>normals (deg)</th>"
    << "<th>perfect-transfer floor's normals</th></tr>";
  auto row = [&](const std::string& label, const ErrorSummary& e, double tf, double f,
                 const ErrorSummary& held, double angle, double floor_angle) {
    h << "<tr><td>" << escape(label) << "</td><td>" << format("%.3f", e.rms_mm) << "</td><td>"
      << format("%.3f", e.p95_mm) << "</td><td>" << format("%.3f", e.normal_mm) << "</td><td>"
      << format("%.3f", e.sliding_mm) << "</td><td>" << format("%.3f", tf) << "</td><td>" << format("%.3f", f)
      << "</td><td>" << (held.entries > 0 ? format("%.3f", held.rms_mm) : std::string("-")) << "</td><td>"
      << format("%.1f", angle) << "</td><td>" << format("%.1f", floor_angle) << "</td></tr>";
  };
  for (const VisemeCorrespondence& v : c.visemes)
    row(v.label, v.moving, v.transfer_floor_mm, v.floor_mm, v.held_out_moving, v.normal_angle_deg,
        v.transfer_floor_normal_angle_deg);
  row("all", c.moving, c.transfer_floor_mm, c.floor_mm, c.held_out_moving, c.normal_angle_deg,
      c.transfer_floor_normal_angle_deg);
  h << "</table>";
  return h.str();
}

}  // namespace

json build_report_json(const BuildResult& r, const TruthReport* truth) {
  json j;
  j["timings_s"] = json::object();
  for (const auto& t : r.timings) j["timings_s"][t.stage] = t.seconds;
  j["sparse"] = sparse_json(r);
  j["triangulation"] = triangulation_json(r);
  j["visemes"] = visemes_json(r);
  j["reference"] = r.visemes.empty() ? "" : r.visemes[r.reference].label;
  j["dense"] = dense_json(r);
  if (!r.openings.visemes.empty()) j["mouth_openings"] = mouth_openings_json(r);
  if (!r.model.parts.empty()) j["head_parts"] = head_parts_json(r);
  j["marker_paint_removal"] = {{"dots", r.paint_removal.blobs},
                               {"larger_white_areas_kept", r.paint_removal.kept_blobs},
                               {"texels", r.paint_removal.texels},
                               {"sweeps", r.paint_removal.sweeps}};
  if (truth) j["truth"] = truth_json(*truth);
  j["warnings"] = r.warnings;
  return j;
}

std::string build_summary(const BuildResult& r, const TruthReport* truth) {
  std::ostringstream s;
  const SparseModel& m = r.sparse.model;
  s << "sparse: " << m.marker_count() << " markers, " << m.mode_count() << " modes, explained";
  double cum = 0;
  for (int k = 0; k < m.mode_count(); ++k) cum += m.explained_variance[k];
  s << format(" %.1f %%", 100 * cum) << ", EM " << r.sparse.pca.iterations << " iterations ("
    << to_string(r.sparse.pca.stop_reason) << ")\n";
  s << "viseme  vertices  ICP rms  inliers  iters  dots matched  hit rate  refused  folds  LOO median / p95 "
       "(mm)\n";
  for (const auto& v : r.visemes) {
    char buf[240];
    // A negative leave-one-out error: not computed (the build was told to skip it).
    const std::string loo = v.loo_median >= 0 ? format("%6.3f / %.3f", v.loo_median, v.loo_p95) : "     - / -";
    std::snprintf(buf, sizeof buf, "%-7s %8d  %7.3f  %6.1f%%  %5d  %5d%s  %7.2f%%  %6.1f%%  %5d  %s%s\n",
                  v.label.c_str(), v.vertices, v.fit.rms, 100 * v.fit.inlier_fraction, v.fit.iterations,
                  v.dot_fit.matched, v.dot_fit.used ? "      " : " (off)", 100 * v.hit_rate, 100 * v.refused,
                  v.folded_triangles, loo.c_str(), &v == &r.visemes[r.reference] ? "  (reference)" : "");
    s << buf;
  }
  s << "dense: " << r.model.vertex_count() << " vertices, " << r.matched.covered << " inside the sparse coverage, "
    << r.dense.solved_count << " solved";
  long rejected = 0;
  for (int c : r.dense.rejected_neighbour) rejected += c;
  for (int c : r.dense.rejected_residual) rejected += c;
  s << ", " << rejected << " transferred points rejected as outliers\n";
  {
    std::vector<double> med, p95;
    for (const auto& v : r.visemes)
      if (v.loo_median >= 0) med.push_back(v.loo_median), p95.push_back(v.loo_p95);
    if (!med.empty()) {
      std::sort(med.begin(), med.end());
      std::sort(p95.begin(), p95.end());
      s << format("leave-one-viseme-out: median of medians %.3f mm", med[med.size() / 2])
        << format(", median p95 %.3f mm", p95[p95.size() / 2]) << format(", worst p95 %.3f mm\n", p95.back());
    }
  }
  if (truth) s << truth_summary(*truth);
  s << "time:";
  for (const auto& t : r.timings) s << format(" %.3f s", t.seconds).insert(0, " " + t.stage);
  s << "\n";
  return s.str();
}

std::string build_report_html(const BuildResult& r, const TruthReport* truth) {
  const SparseModel& m = r.sparse.model;
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset='utf-8'><title>densehead build report</title><style>"
       "body{font-family:sans-serif;margin:24px;max-width:1000px}svg{margin:6px;border:1px solid #ddd}"
       "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
       "</style></head><body><h1>densehead build report</h1>";
  std::vector<double> obj;
  std::vector<std::string> it;
  for (const auto& e : r.sparse.pca.log) obj.push_back(e.objective), it.push_back(std::to_string(e.iteration));
  h << chart("EM objective per iteration (paper §3)", obj, it, false, "J (mm²)", true);
  h << marker_view(r);
  std::vector<double> ev;
  std::vector<std::string> modes;
  for (int k = 0; k < m.mode_count(); ++k) ev.push_back(100 * m.explained_variance[k]), modes.push_back(std::to_string(k + 1));
  h << chart("Explained variance per mode", ev, modes, true, "%");
  std::vector<double> rms, loo, hit;
  std::vector<std::string> labels;
  for (const auto& v : r.visemes) {
    rms.push_back(v.fit.rms), loo.push_back(std::max(0.0, v.loo_median)), hit.push_back(100 * v.hit_rate);
    labels.push_back(v.label);
  }
  h << chart("ICP residual per viseme", rms, labels, true, "RMS (mm)");
  h << chart("Leave-one-viseme-out error (median)", loo, labels, true, "mm");
  h << chart("Transfer hit rate per viseme", hit, labels, true, "%");
  {
    std::vector<double> hist(r.visemes.size() + 1, 0.0);
    std::vector<std::string> counts;
    for (int c : r.dense.viseme_count) hist[std::min<size_t>(static_cast<size_t>(c), hist.size() - 1)] += 1;
    for (size_t c = 0; c < hist.size(); ++c) counts.push_back(std::to_string(c));
    h << chart("Dense vertices by number of visemes used", hist, counts, true, "vertices");
  }
  h << mouth_openings_section(r);
  h << "<h2>Visemes</h2><table><tr><th>label</th><th>vertices</th><th>ICP RMS (mm)</th><th>inliers</th>"
       "<th>iterations</th><th>dots matched (used)</th><th>hit rate</th><th>refused</th><th>LOO median (mm)</th>"
       "<th>LOO p95 (mm)</th></tr>";
  for (const auto& v : r.visemes)
    h << "<tr><td>" << escape(v.label) << "</td><td>" << v.vertices << "</td><td>" << format("%.3f", v.fit.rms) << "</td><td>"
      << format("%.1f %%", 100 * v.fit.inlier_fraction) << "</td><td>" << v.fit.iterations << "</td><td>"
      << v.dot_fit.matched << " of " << v.dots_found << (v.dot_fit.used ? "" : " (not used)") << "</td><td>"
      << format("%.2f %%", 100 * v.hit_rate) << "</td><td>" << format("%.1f %%", 100 * v.refused) << "</td><td>"
      << (v.loo_median >= 0 ? format("%.3f", v.loo_median) : "—") << "</td><td>"
      << (v.loo_median >= 0 ? format("%.3f", v.loo_p95) : "—") << "</td></tr>";
  h << "</table>";
  if (truth) h << truth_section(*truth);
  h << "<h2>Summary</h2><pre>" << escape(build_summary(r, truth)) << "</pre></body></html>\n";
  return h.str();
}

}  // namespace dh
