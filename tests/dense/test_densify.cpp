// ctest: one-process, group=synthetic-face
// The densification (dense/densify.h, paper §4.1, eq. 3) on the synthetic face (fixture:
// synthetic_pipeline.h): new faces predicted from their sparse coefficients against the truth.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "dense/densify.h"
#include "synthetic_pipeline.h"

using namespace dh;
using namespace dh::test;

TEST_CASE("densify recovers the dense modes: new faces from their sparse coefficients") {
  const Pipeline& p = pipeline();
  const auto& ref = p.set.scans[0];
  const auto& dense = p.dense;
  const SparseModel& model = p.set.model;
  const auto& face = test::ict_face();
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> rms, med_err;
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd z(model.mode_count());
    for (int k = 0; k < z.size(); ++k) z[k] = u(rng);
    const Eigen::VectorXf w = p.set.mixing * z.cast<float>();
    const RowMatrixX3f truth_mesh = face.deformed(w);
    Eigen::VectorXd x(3 * model.marker_count());
    for (int i = 0; i < model.marker_count(); ++i)
      x.segment<3>(3 * i) = truth_mesh.row(p.set.marker_vertices[i]).cast<double>().transpose();
    const Eigen::VectorXd alpha = model.modes.transpose() * (x - model.mean);
    const Eigen::MatrixX3d pred = dense_shape(dense, alpha);
    double sum = 0;
    std::vector<double> err;
    for (int v = 0; v < pred.rows(); ++v) {
      if (!dense.solved[v] || ref.source_triangle[v] < 0) continue;
      err.push_back((pred.row(v).transpose() -
                     test::true_location(truth_mesh, ref.source_triangle[v], ref.source_bary[v]))
                        .norm());
      sum += err.back() * err.back();
    }
    rms.push_back(std::sqrt(sum / static_cast<double>(err.size())));
    med_err.push_back(median(err));
  }
  const double med = median(rms), med_med = median(med_err);
  std::printf(
      "densify (synthetic): %d solved vertices; new faces: median vertex error %.3f mm, RMS %.3f mm\n",
      dense.solved_count, med_med, med);
  // The transfer's normal agreement test (normal_transfer.h) leaves unsolved the vertices it refuses in
  // several visemes: 3831 of 4566 covered (4450 without it), the new faces' RMS 0.26 mm (1.01 without).
  CHECK(dense.solved_count > p.matched.covered * 8 / 10);
  // The RMS is dominated by inner-lip vertices the transfer cannot follow (paper §5 notes the same).
  CHECK(med_med < 0.3);
  CHECK(med < 0.4);
}
