// The build's second pass: entries from the first model (see first_model_entries.h).
#include "dense/first_model_entries.h"

#include <cmath>

#include "common/error.h"
#include "common/mesh_normals.h"
#include "common/parallel_for.h"
#include "dense/normal_slide.h"
#include "dense/ray_caster.h"

namespace dh {
namespace {

// A vertex to look for, how far from the first model's prediction, and whether its entry slides
// (FirstModelEntryOptions::skin_slide).
struct Candidate {
  int vertex;
  float reach_mm;
  bool slides;
};

// The band's vertices (on the inner lip, not the rim, given a shape by the first model's fill), then the
// skin past the solved region (every vertex the first model did not solve, with options.past_solved).
std::vector<Candidate> candidates(const DensifyResult& first, const MatchedVisemes& matched,
                                  const FirstModelEntryOptions& options, FirstModelEntries* r) {
  std::vector<Candidate> out;
  const size_t V = first.solved.size();
  for (size_t v = 0; v < V; ++v)
    if (v < matched.inner_lip.size() && matched.inner_lip[v] && !(v < matched.on_rim.size() && matched.on_rim[v]) &&
        first.solved[v])
      out.push_back({static_cast<int>(v), static_cast<float>(options.band_reach_mm), false});
  r->band.vertices = static_cast<int>(out.size());
  if (options.past_solved)
    for (size_t v = 0; v < V; ++v)
      if (!first.solved[v])
        out.push_back({static_cast<int>(v), static_cast<float>(options.skin_reach_mm), true});
  r->past_solved.vertices = static_cast<int>(out.size()) - r->band.vertices;
  return out;
}

// Viseme i's entries: each candidate's place in the first model at β_i, along the model's normal there, to
// the scan's nearest crossing within its reach, onto the scan's tangent plane; the skin past the solved
// region's then slid towards where the scan faces as the model does there (options.skin_slide,
// normal_slide.h). A vertex that has the
// transfer's entry in this viseme keeps it (the skin past the solved region may have a few: fewer than the
// densification needs). Marks `found` per candidate.
void entries_of_viseme(const DensifyResult& first, const Eigen::VectorXd& beta, const TransferViseme& viseme,
                       const RowMatrixX3i& reference_triangles, const std::vector<Candidate>& candidates,
                       const FirstModelEntryOptions& options, Eigen::MatrixX3d* positions,
                       std::vector<std::uint8_t>* present, std::vector<std::uint8_t>* found) {
  const RowMatrixX3f shape = dense_shape(first, beta).cast<float>();  // V × 3, head frame
  const RowMatrixX3f model_normals = vertex_normals(shape, reference_triangles);
  const RowMatrixX3f scan_normals = vertex_normals(*viseme.positions, *viseme.triangles);
  const RayCaster caster(*viseme.positions, *viseme.triangles);
  const bool slide = options.skin_slide.angle_deg > 0;
  const RowMatrixX3f smooth =
      slide ? smoothed_vertex_normals(*viseme.triangles, scan_normals, options.normal_smoothing_rings)
            : RowMatrixX3f();
  const SlideSurface surface{&caster, viseme.positions, viseme.triangles, &smooth, &scan_normals};
  for (size_t c = 0; c < candidates.size(); ++c) {
    const int v = candidates[c].vertex;
    if ((*present)[v]) continue;
    const Eigen::Vector3f P = shape.row(v).transpose(), N = model_normals.row(v).transpose();
    if (N.squaredNorm() == 0) continue;  // a vertex in no triangle: no direction to look along
    int triangle = -1;
    const float t = caster.nearest_crossing(P, N, candidates[c].reach_mm, &triangle);
    if (std::isnan(t)) continue;
    const Eigen::Vector3d hit = (P + t * N).cast<double>();
    ScanPoint entry{onto_tangent_plane(P.cast<double>(), hit, triangle, *viseme.positions, *viseme.triangles,
                                       scan_normals),
                    hit, triangle};
    if (slide && candidates[c].slides)
      entry = slide_towards_normal(entry, N.cast<double>().normalized(), surface, options.skin_slide);
    positions->row(v) = entry.point.transpose();
    (*present)[v] = 1;
    (*found)[c] = 1;
  }
}

}  // namespace

FirstModelEntries first_model_entries(const DensifyResult& first, const Eigen::MatrixXd& beta,
                                      const MatchedVisemes& matched, const std::vector<TransferViseme>& visemes,
                                      int reference, const RowMatrixX3i& reference_triangles,
                                      const Eigen::MatrixXd& prior_modes, const FirstModelEntryOptions& options,
                                      int threads) {
  const int d = static_cast<int>(visemes.size());
  if (beta.rows() != d || static_cast<int>(matched.positions.size()) != d)
    throw Error("first model's entries: " + std::to_string(d) + " visemes, but " + std::to_string(beta.rows()) +
                " rows of coefficients and " + std::to_string(matched.positions.size()) + " matched visemes");
  FirstModelEntries r;
  r.matched = matched;
  r.prior_modes = prior_modes;
  const std::vector<Candidate> sought = candidates(first, matched, options, &r);
  // The first model is the best guess these vertices had: the prior where their entries leave β open.
  if (r.prior_modes.rows() == first.modes.rows())
    for (const Candidate& c : sought) r.prior_modes.middleRows(3 * c.vertex, 3) = first.modes.middleRows(3 * c.vertex, 3);
  std::vector<std::vector<std::uint8_t>> found(d, std::vector<std::uint8_t>(sought.size(), 0));
  parallel_for(d, threads, [&](int i) {
    if (i == reference) return;
    entries_of_viseme(first, beta.row(i).transpose(), visemes[i], reference_triangles, sought, options,
                      &r.matched.positions[i], &r.matched.present[i], &found[i]);
  });
  // The reference's entries are its own vertices (the transfer gave them inside the sparse coverage): the
  // skin past the solved region takes them now too.
  const RowMatrixX3f& reference_vertices = *visemes[reference].positions;
  for (const Candidate& c : sought) {
    r.matched.positions[reference].row(c.vertex) = reference_vertices.row(c.vertex).cast<double>();
    r.matched.present[reference][c.vertex] = 1;
  }
  for (int i = 0; i < d; ++i) {
    if (i == reference) continue;
    for (size_t c = 0; c < sought.size(); ++c) {
      FirstModelEntryCount& count = static_cast<int>(c) < r.band.vertices ? r.band : r.past_solved;
      count.entries += found[i][c];
      ++count.sought;
    }
  }
  return r;
}

}  // namespace dh
