// folded_triangles.h: a triangle counts where the coefficients turn it over, and only there.
#include <doctest/doctest.h>

#include "dense/folded_triangles.h"

TEST_CASE("folded triangles: a corner pulled across the opposite edge turns its triangle over") {
  // Two triangles of the unit square; the mode moves vertex 2 (0, 1, 0) straight down by 1 mm per unit of α.
  dh::RowMatrixX3f mean(4, 3);
  mean << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0;
  dh::RowMatrixX3i triangles(2, 3);
  triangles << 0, 1, 2, 1, 3, 2;
  Eigen::MatrixXf modes = Eigen::MatrixXf::Zero(12, 1);
  modes(3 * 2 + 1, 0) = -1;
  auto folds = [&](double a) { return dh::folded_triangle_count(mean, triangles, modes, Eigen::VectorXd::Constant(1, a)); };
  CHECK(folds(0.0) == 0);
  CHECK(folds(0.5) == 0);  // (0, 0.5): both triangles still face +z
  // (0, −0.5): below the edge 0–1, so triangle 0 faces −z; triangle 1's corner (0, −0.5) is still on its
  // side of the edge 1–3 (x < 1), so it keeps its side.
  CHECK(folds(1.5) == 1);
  CHECK(folds(-0.5) == 0);  // up to (0, 1.5): stretched, not turned
  // A triangle of no area on the mean has no side to turn from.
  triangles.row(1) << 0, 0, 1;
  CHECK(folds(1.5) == 1);
}
