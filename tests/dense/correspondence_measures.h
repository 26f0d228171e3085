// Dense error at the same physical points (issue 13): every viseme rebuilt through the model with its own
// coefficients, against the truth at the reference vertices' true places (correspondence, not
// point-to-surface), over the region that moves (vertices whose true positions differ by more than 2 mm
// between some two visemes), split along the true surface's normal and across it (sliding), against two
// floors (eq. 3, same β): solved from a perfect transfer's points on the scans as they are, and from the
// true places (perfect_transfer_points says why both); and a ladder of better-informed densifications that
// says where the gap to the floor comes from.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "common/mesh_normals.h"
#include "dense/lip_closure_measures.h"
#include "dense/truth_comparison.h"

namespace dh::test {

// Vertices whose true positions over the visemes span more than `mm` (the moving region).
inline std::vector<int> moving_vertices(const std::vector<Eigen::MatrixX3d>& truth, double mm = 2.0) {
  return dh::moving_vertices(truth, mm);
}

struct CorrespondenceMeasures {
  int moving = 0;
  double rms_mm = 0, p95_mm = 0;         // over every viseme and moving vertex
  double normal_mm = 0, tangential_mm = 0;  // the RMS split along / across the true surface normal
  double floor_rms_mm = 0;           // eq. 3 from the true places (as if the scans had no noise)
  double transfer_floor_rms_mm = 0;  // eq. 3 from a perfect transfer's points on the scans as they are
  long off_the_scans = 0;            // … of which entries (every vertex) fell where the scan has no skin
  double worst_viseme_rms_mm = 0;
  std::string worst_viseme;
  double ratio() const { return rms_mm / floor_rms_mm; }
  double transfer_ratio() const { return rms_mm / transfer_floor_rms_mm; }
  double held_out_rms_mm = 0;        // each viseme rebuilt by the leave-one-out model without it
  long held_out_entries = 0;         // … over the moving vertices those models solved
};

inline CorrespondenceMeasures correspondence_measures(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth) {
  CorrespondenceMeasures c;
  const std::vector<int> moving = moving_vertices(truth);
  c.moving = static_cast<int>(moving.size());
  std::vector<double> errors;
  const std::vector<Eigen::MatrixX3d> perfect = perfect_transfer_points(s, truth, &c.off_the_scans);
  double sum = 0, normal = 0, floor_sum = 0, transfer_floor_sum = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const Eigen::MatrixX3d model = dense_shape(s.build.dense, s.build.visemes[i].fit.alpha);
    const Eigen::MatrixX3d floor = floor_shape(s, truth, static_cast<int>(i));
    const Eigen::MatrixX3d transfer_floor = floor_shape(s, perfect, static_cast<int>(i));
    const Eigen::MatrixX3d n = vertex_normals(truth[i], s.build.model.mean.triangles);
    double viseme_sum = 0;
    for (int v : moving) {
      const Eigen::RowVector3d e = model.row(v) - truth[i].row(v);
      errors.push_back(e.norm());
      viseme_sum += e.squaredNorm();
      normal += std::pow(e.dot(n.row(v)), 2);
      floor_sum += (floor.row(v) - truth[i].row(v)).squaredNorm();
      transfer_floor_sum += (transfer_floor.row(v) - truth[i].row(v)).squaredNorm();
    }
    sum += viseme_sum;
    const double viseme_rms = std::sqrt(viseme_sum / std::max<size_t>(1, moving.size()));
    if (viseme_rms > c.worst_viseme_rms_mm) c.worst_viseme_rms_mm = viseme_rms, c.worst_viseme = s.build.visemes[i].label;
  }
  const double n_entries = std::max<double>(1, static_cast<double>(errors.size()));
  c.rms_mm = std::sqrt(sum / n_entries);
  c.normal_mm = std::sqrt(normal / n_entries);
  c.tangential_mm = std::sqrt(std::max(0.0, sum - normal) / n_entries);
  c.floor_rms_mm = std::sqrt(floor_sum / n_entries);
  c.transfer_floor_rms_mm = std::sqrt(transfer_floor_sum / n_entries);
  std::sort(errors.begin(), errors.end());
  c.p95_mm = errors.empty() ? 0 : errors[static_cast<size_t>(0.95 * static_cast<double>(errors.size() - 1))];
  return c;
}

// The moving region's RMS when the densification is handed better data (the first rung is the model as
// built), and the transferred entries' own error there.
inline void print_correspondence_ladder(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth) {
  const std::vector<int> moving = moving_vertices(truth);
  const std::vector<Eigen::MatrixX3d> perfect = perfect_transfer_points(s, truth);
  const int d = static_cast<int>(truth.size());
  auto rung = [&](const std::vector<Eigen::MatrixX3d>* points, bool all_present, bool prior) {
    const DensifyResult r = densify_with(s, points, all_present, prior);
    double sum = 0;
    for (int i = 0; i < d; ++i) sum += std::pow(rms_over(dense_shape(r, s.build.visemes[i].fit.alpha), truth[i], moving), 2);
    return std::sqrt(sum / d);
  };
  double sum = 0;
  long present = 0, total = 0;
  for (int i = 0; i < d; ++i)
    for (int v : moving) {
      ++total;
      if (!s.build.matched.present[i][v]) continue;
      sum += (s.build.matched.positions[i].row(v) - truth[i].row(v)).squaredNorm();
      ++present;
    }
  std::printf("  correspondence ladder (moving RMS, mm): ours %.3f | a perfect transfer's points at the transferred "
              "entries %.3f | the true places there %.3f | every entry present %.3f | and no mode prior (the floor "
              "from the true places) %.3f; the transferred entries there: %.0f %% present, %.3f mm RMS from their "
              "true places\n",
              rung(nullptr, false, true), rung(&perfect, false, true), rung(&truth, false, true),
              rung(&truth, true, true), rung(&truth, true, false),
              100.0 * static_cast<double>(present) / static_cast<double>(std::max(1L, total)),
              present ? std::sqrt(sum / static_cast<double>(present)) : 0.0);
}

// Coverage (issue 13): the truly moving vertices (more than 1 mm between some two visemes) that the
// densification did not solve (outside the sparse coverage or seen in too few visemes), carried there by the
// extension past the solved region (densify.h), split by how much of the solved motion reaches them (its
// weight at least 1/2, or less), and their error against the floor's there.
inline void print_coverage(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth) {
  const std::vector<int> moving = moving_vertices(truth, 1.0);
  std::vector<int> near, far;
  for (int v : moving) {
    if (s.build.dense.solved[v]) continue;
    (s.build.dense.weight[v] >= 0.5 ? near : far).push_back(v);
  }
  auto rms = [&](const std::vector<int>& rows, bool floor) {
    double sum = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
      const Eigen::MatrixX3d shape = floor ? floor_shape(s, truth, static_cast<int>(i))
                                           : dense_shape(s.build.dense, s.build.visemes[i].fit.alpha);
      sum += std::pow(rms_over(shape, truth[i], rows), 2);
    }
    return std::sqrt(sum / static_cast<double>(truth.size()));
  };
  std::printf("  coverage: %zu vertices move more than 1 mm; %zu (%.1f %%) are not solved: %zu carried at weight >= "
              "1/2 (RMS %.3f mm, floor %.3f), %zu below (RMS %.3f mm, floor %.3f)\n",
              moving.size(), near.size() + far.size(),
              100.0 * static_cast<double>(near.size() + far.size()) / static_cast<double>(std::max<size_t>(1, moving.size())),
              near.size(), rms(near, false), rms(near, true), far.size(), rms(far, false), rms(far, true));
}

// The library's truth comparison (truth_comparison.h, what `build --truth` reports) on the same truth: it
// must agree with the measures above, which compute the same figures their own way; and it adds the
// leave-one-viseme-out form.
inline void compare_with_the_library(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth,
                                     CorrespondenceMeasures* c) {
  const std::vector<Eigen::MatrixX3d> perfect = perfect_transfer_points(s, truth);
  std::vector<VisemeTruth> visemes;
  for (size_t i = 0; i < truth.size(); ++i) visemes.push_back({s.build.visemes[i].label, truth[i], perfect[i]});
  const CorrespondenceReport r =
      compare_with_truth(s.build.dense, visemes_alpha(s), visemes, s.build.model.mean.triangles, s.build.held_out);
  CHECK(r.moving_vertices == c->moving);
  CHECK(r.moving.rms_mm == doctest::Approx(c->rms_mm).epsilon(1e-9));
  CHECK(r.moving.p95_mm == doctest::Approx(c->p95_mm).epsilon(1e-9));
  CHECK(r.moving.normal_mm == doctest::Approx(c->normal_mm).epsilon(1e-9));
  CHECK(r.floor_mm == doctest::Approx(c->floor_rms_mm).epsilon(1e-9));
  CHECK(r.transfer_floor_mm == doctest::Approx(c->transfer_floor_rms_mm).epsilon(1e-9));
  CHECK(r.worst_viseme == c->worst_viseme);
  c->held_out_rms_mm = r.held_out_moving.rms_mm;
  c->held_out_entries = r.held_out_moving.entries;
}

inline CorrespondenceMeasures report_correspondence(const BuiltSample& s, const std::vector<Eigen::MatrixX3d>& truth,
                                                    const char* name) {
  CorrespondenceMeasures c = correspondence_measures(s, truth);
  compare_with_the_library(s, truth, &c);
  std::printf("correspondence (%s): moving region %d vertices, RMS %.3f mm (along the normal %.3f, sliding %.3f), "
              "p95 %.3f mm, perfect-transfer floor %.3f mm (%.2fx; %ld of the scans' points missing, true places "
              "there), floor from the true places %.3f mm (%.2fx), worst viseme /%s/ %.3f mm\n",
              name, c.moving, c.rms_mm, c.normal_mm, c.tangential_mm, c.p95_mm, c.transfer_floor_rms_mm,
              c.transfer_ratio(), c.off_the_scans, c.floor_rms_mm, c.ratio(), c.worst_viseme.c_str(),
              c.worst_viseme_rms_mm);
  std::printf("  each viseme rebuilt by the leave-one-out model without it: %.3f mm RMS over the moving vertices those "
              "models solved (%.0f %% of them)\n", c.held_out_rms_mm,
              100.0 * static_cast<double>(c.held_out_entries) / std::max(1.0, static_cast<double>(c.moving) * static_cast<double>(truth.size())));
  print_correspondence_ladder(s, truth);
  print_coverage(s, truth);
  return c;
}

}  // namespace dh::test
