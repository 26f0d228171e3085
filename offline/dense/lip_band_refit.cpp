// The inner lip's entries from the model's first pass (see lip_band_refit.h).
#include "dense/lip_band_refit.h"

#include <cmath>

#include "common/error.h"
#include "common/mesh_normals.h"
#include "common/parallel_for.h"
#include "dense/ray_caster.h"

namespace dh {
namespace {

// The band vertices to look for: on the inner lip, not the rim, given a shape by the first model.
std::vector<int> band_candidates(const DensifyResult& first, const MatchedVisemes& matched) {
  std::vector<int> out;
  for (size_t v = 0; v < matched.inner_lip.size(); ++v)
    if (matched.inner_lip[v] && !(v < matched.on_rim.size() && matched.on_rim[v]) && first.solved[v])
      out.push_back(static_cast<int>(v));
  return out;
}

// Viseme i's band entries: each candidate's place in the first model at β_i, along the model's normal there,
// to the scan's nearest crossing within reach, onto the scan's tangent plane. Returns the entries found.
long band_entries_of_viseme(const DensifyResult& first, const Eigen::VectorXd& beta, const TransferViseme& viseme,
                            const RowMatrixX3i& reference_triangles, const std::vector<int>& candidates,
                            double reach_mm, Eigen::MatrixX3d* positions, std::vector<std::uint8_t>* present) {
  const RowMatrixX3f shape = dense_shape(first, beta).cast<float>();  // V × 3, head frame
  const RowMatrixX3f model_normals = vertex_normals(shape, reference_triangles);
  const RowMatrixX3f scan_normals = vertex_normals(*viseme.positions, *viseme.triangles);
  const RayCaster caster(*viseme.positions, *viseme.triangles);
  long found = 0;
  for (int v : candidates) {
    const Eigen::Vector3f P = shape.row(v).transpose(), N = model_normals.row(v).transpose();
    if (N.squaredNorm() == 0) continue;  // a vertex in no triangle: no direction to look along
    int triangle = -1;
    const float t = caster.nearest_crossing(P, N, static_cast<float>(reach_mm), &triangle);
    if (std::isnan(t)) continue;
    const Eigen::Vector3d hit = (P + t * N).cast<double>();
    positions->row(v) =
        onto_tangent_plane(P.cast<double>(), hit, triangle, *viseme.positions, *viseme.triangles, scan_normals)
            .transpose();
    (*present)[v] = 1;
    ++found;
  }
  return found;
}

}  // namespace

LipBandRefitResult lip_band_entries(const DensifyResult& first, const Eigen::MatrixXd& beta,
                                    const MatchedVisemes& matched, const std::vector<TransferViseme>& visemes,
                                    int reference, const RowMatrixX3i& reference_triangles,
                                    const Eigen::MatrixXd& prior_modes, const LipBandRefitOptions& options,
                                    int threads) {
  const int d = static_cast<int>(visemes.size());
  if (beta.rows() != d || static_cast<int>(matched.positions.size()) != d)
    throw Error("lip band refit: " + std::to_string(d) + " visemes, but " + std::to_string(beta.rows()) +
                " rows of coefficients and " + std::to_string(matched.positions.size()) + " matched visemes");
  LipBandRefitResult r;
  r.matched = matched;
  r.prior_modes = prior_modes;
  const std::vector<int> candidates = band_candidates(first, matched);
  r.band_vertices = static_cast<int>(candidates.size());
  for (int v : candidates)  // the fill is the band's best guess: the prior where its entries leave β open
    if (r.prior_modes.rows() == first.modes.rows()) r.prior_modes.middleRows(3 * v, 3) = first.modes.middleRows(3 * v, 3);
  std::vector<long> found(d, 0);
  parallel_for(d, threads, [&](int i) {
    if (i == reference) return;  // the reference's entries are its own vertices already
    found[i] = band_entries_of_viseme(first, beta.row(i).transpose(), visemes[i], reference_triangles, candidates,
                                      options.reach_mm, &r.matched.positions[i], &r.matched.present[i]);
  });
  for (int i = 0; i < d; ++i) r.entries += found[i];
  r.candidates = static_cast<long>(candidates.size()) * (d - 1);
  return r;
}

}  // namespace dh
