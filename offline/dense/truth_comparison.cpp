#include "dense/truth_comparison.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "common/error.h"
#include "common/format.h"
#include "common/mesh_normals.h"
#include "dense/closest_point.h"

namespace dh {

namespace {

// The errors of `shape` against `places` over `rows`, split by the true `normals` (V × 3, unit).
struct ErrorSums {
  std::vector<double> norms;
  double squared = 0, normal = 0;

  void add(const Eigen::MatrixX3d& shape, const Eigen::MatrixX3d& places, const Eigen::MatrixX3d& normals,
           const std::vector<int>& rows) {
    for (int v : rows) {
      const Eigen::RowVector3d e = shape.row(v) - places.row(v);
      norms.push_back(e.norm());
      squared += e.squaredNorm();
      normal += std::pow(e.dot(normals.row(v)), 2);
    }
  }
  void add(const ErrorSums& other) {
    norms.insert(norms.end(), other.norms.begin(), other.norms.end());
    squared += other.squared, normal += other.normal;
  }
  ErrorSummary summary() const {
    ErrorSummary s;
    s.entries = static_cast<long>(norms.size());
    if (norms.empty()) return s;
    const double n = static_cast<double>(norms.size());
    s.rms_mm = std::sqrt(squared / n);
    s.normal_mm = std::sqrt(normal / n);
    s.sliding_mm = std::sqrt(std::max(0.0, squared - normal) / n);
    std::vector<double> sorted = norms;
    const size_t k = static_cast<size_t>(0.95 * static_cast<double>(sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
    s.p95_mm = sorted[k];
    return s;
  }
};

// The angles between each triangle's normal on `shape` and on `places` (degrees), over the triangles whose
// corners are all `in`: their squares summed into *sum and counted into *count; returns this shape's RMS.
double normal_angles(const Eigen::MatrixX3d& shape, const Eigen::MatrixX3d& places,
                     const RowMatrixX3i& triangles, const std::vector<std::uint8_t>& in, double* sum,
                     long* count) {
  double here = 0;
  long n = 0;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const int a = triangles(f, 0), b = triangles(f, 1), c = triangles(f, 2);
    if (!(in[a] && in[b] && in[c])) continue;
    auto normal = [&](const Eigen::MatrixX3d& x) {
      const Eigen::Vector3d pa = x.row(a), pb = x.row(b), pc = x.row(c);
      return Eigen::Vector3d((pb - pa).cross(pc - pa));
    };
    const Eigen::Vector3d truth = normal(places), model = normal(shape);
    if (truth.squaredNorm() == 0 || model.squaredNorm() == 0) continue;
    const double angle = std::atan2(truth.cross(model).norm(), truth.dot(model)) * 180 / std::numbers::pi;
    here += angle * angle;
    ++n;
  }
  *sum += here;
  *count += n;
  return n ? std::sqrt(here / static_cast<double>(n)) : 0.0;
}

double rms_over(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b, const std::vector<int>& rows, double* sum) {
  double here = 0;
  for (int v : rows) here += (a.row(v) - b.row(v)).squaredNorm();
  *sum += here;
  return rows.empty() ? 0 : std::sqrt(here / static_cast<double>(rows.size()));
}

void check_counts(const DensifyResult& dense, const Eigen::MatrixXd& alpha, const std::vector<VisemeTruth>& truth,
                  const std::vector<HeldOutShape>& held_out) {
  const Eigen::Index V = dense.mean.rows();
  if (truth.size() != static_cast<size_t>(alpha.rows()) || truth.empty())
    throw Error(format("truth comparison: %zu visemes of truth for %td visemes of α", truth.size(), alpha.rows()));
  if (alpha.cols() != dense.modes.cols())
    throw Error(format("truth comparison: α has %td coefficients, the model %td modes", alpha.cols(), dense.modes.cols()));
  for (const VisemeTruth& t : truth)
    if (t.places.rows() != V || t.scan_points.rows() != V)
      throw Error(format("truth comparison: viseme %s has %td true places and %td scan points for a model of %td "
                         "vertices", t.label.c_str(), t.places.rows(), t.scan_points.rows(), V));
  if (!held_out.empty() && held_out.size() != truth.size())
    throw Error(format("truth comparison: %zu held-out shapes for %zu visemes", held_out.size(), truth.size()));
  for (const HeldOutShape& h : held_out)
    if (h.shape.rows() != V || h.solved.size() != static_cast<size_t>(V))
      throw Error(format("truth comparison: a held-out shape of %td vertices, not %td", h.shape.rows(), V));
}

}  // namespace

Eigen::MatrixX3d least_squares_floor(const Eigen::MatrixXd& beta, const std::vector<Eigen::MatrixX3d>& points, int at) {
  const Eigen::Index d = beta.rows(), q = beta.cols();
  Eigen::MatrixXd G(d, q + 1);
  G.col(0).setOnes();
  G.rightCols(q) = beta;
  // One d × d map for every vertex: the fitted value at `at` is g_at (GᵀG)⁻¹ Gᵀ x.
  const Eigen::RowVectorXd hat = G.row(at) * (G.transpose() * G).ldlt().solve(G.transpose());
  const Eigen::Index V = points.front().rows();
  Eigen::MatrixX3d out = Eigen::MatrixX3d::Zero(V, 3);
  for (Eigen::Index i = 0; i < d; ++i) out += hat[i] * points[static_cast<size_t>(i)];
  return out;
}

std::vector<int> moving_vertices(const std::vector<Eigen::MatrixX3d>& places, double mm) {
  std::vector<int> out;
  if (places.empty()) return out;
  for (Eigen::Index v = 0; v < places.front().rows(); ++v) {
    double span = 0;
    for (size_t i = 0; i < places.size(); ++i)
      for (size_t j = i + 1; j < places.size(); ++j) span = std::max(span, (places[i].row(v) - places[j].row(v)).norm());
    if (span > mm) out.push_back(static_cast<int>(v));
  }
  return out;
}

Eigen::MatrixX3d points_on_scan(const Eigen::MatrixX3d& places, const RowMatrixX3f& true_positions,
                                const RowMatrixX3i& triangles, const RowMatrixX3f& noisy, double missing_mm,
                                long* missing) {
  if (noisy.rows() != true_positions.rows())
    throw Error(format("points on a scan: %td noisy vertices for %td true ones", noisy.rows(), true_positions.rows()));
  const TriangleBvh surface(true_positions, triangles);
  Eigen::MatrixX3d out = places;
  for (Eigen::Index v = 0; v < places.rows(); ++v) {
    const ClosestPointHit hit = surface.closest(places.row(v).transpose().cast<float>());
    if (hit.triangle < 0 || hit.distance_squared > missing_mm * missing_mm) {
      if (missing) ++*missing;
      continue;
    }
    Eigen::RowVector3d p = Eigen::RowVector3d::Zero();
    for (int c = 0; c < 3; ++c) p += hit.barycentric[c] * noisy.row(triangles(hit.triangle, c)).cast<double>();
    out.row(v) = p;
  }
  return out;
}

CorrespondenceReport compare_with_truth(const DensifyResult& dense, const Eigen::MatrixXd& alpha,
                                        const std::vector<VisemeTruth>& truth, const RowMatrixX3i& triangles,
                                        const std::vector<HeldOutShape>& held_out,
                                        const CorrespondenceOptions& options) {
  check_counts(dense, alpha, truth, held_out);
  std::vector<Eigen::MatrixX3d> places, scan_points;
  for (const VisemeTruth& t : truth) places.push_back(t.places), scan_points.push_back(t.scan_points);
  std::vector<int> every(static_cast<size_t>(dense.mean.rows()));
  for (size_t v = 0; v < every.size(); ++v) every[v] = static_cast<int>(v);
  const std::vector<int> moving = moving_vertices(places, options.moving_mm);

  CorrespondenceReport r;
  r.vertices = static_cast<int>(every.size());
  r.moving_vertices = static_cast<int>(moving.size());
  ErrorSums all, moving_sums, held_sums;
  double floor_sum = 0, transfer_floor_sum = 0, worst = -1;
  std::vector<std::uint8_t> in_moving(every.size(), 0);
  for (int v : moving) in_moving[static_cast<size_t>(v)] = 1;
  double angle_sum = 0, floor_angle_sum = 0;
  long angles = 0, floor_angles = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const int at = static_cast<int>(i);
    const Eigen::MatrixX3d model = dense_shape(dense, alpha.row(at).transpose());
    const Eigen::MatrixX3d normals = vertex_normals(places[i], triangles);
    VisemeCorrespondence c;
    c.label = truth[i].label;
    ErrorSums here_all, here_moving;
    here_all.add(model, places[i], normals, every);
    here_moving.add(model, places[i], normals, moving);
    c.all = here_all.summary();
    c.moving = here_moving.summary();
    c.floor_mm = rms_over(least_squares_floor(alpha, places, at), places[i], moving, &floor_sum);
    const Eigen::MatrixX3d transfer_floor = least_squares_floor(alpha, scan_points, at);
    c.transfer_floor_mm = rms_over(transfer_floor, places[i], moving, &transfer_floor_sum);
    c.normal_angle_deg = normal_angles(model, places[i], triangles, in_moving, &angle_sum, &angles);
    c.transfer_floor_normal_angle_deg =
        normal_angles(transfer_floor, places[i], triangles, in_moving, &floor_angle_sum, &floor_angles);
    if (!held_out.empty()) {
      std::vector<int> solved;
      for (int v : moving)
        if (held_out[i].solved[static_cast<size_t>(v)]) solved.push_back(v);
      ErrorSums here_held;
      here_held.add(held_out[i].shape, places[i], normals, solved);
      c.held_out_moving = here_held.summary();
      held_sums.add(here_held);
    }
    all.add(here_all);
    moving_sums.add(here_moving);
    if (c.moving.rms_mm > worst) worst = c.moving.rms_mm, r.worst_viseme = c.label;
    r.visemes.push_back(std::move(c));
  }
  r.all = all.summary();
  r.moving = moving_sums.summary();
  r.held_out_moving = held_sums.summary();
  const double n = static_cast<double>(std::max<long>(1, r.moving.entries));
  r.floor_mm = std::sqrt(floor_sum / n);
  r.transfer_floor_mm = std::sqrt(transfer_floor_sum / n);
  r.normal_angle_deg = angles ? std::sqrt(angle_sum / static_cast<double>(angles)) : 0.0;
  r.transfer_floor_normal_angle_deg =
      floor_angles ? std::sqrt(floor_angle_sum / static_cast<double>(floor_angles)) : 0.0;
  return r;
}

}  // namespace dh
