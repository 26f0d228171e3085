#include "dense/unfold.h"

#include <Eigen/Geometry>
#include <cstdint>

#include "common/error.h"
#include "common/linear_shape.h"
#include "common/mesh_normals.h"

namespace dh {
namespace {

// The visemes' shapes mean + modes·α_i (linear_shape.h) and which of their triangles fold against the mean
// (folded_triangles.h's test), kept up to date as the modes of a few vertices change: only the triangles
// around a changed vertex are tested again. A triangle with a corner that eq. 3 did not solve is not
// tested: that corner has no modes yet (the extension past the solved region gives it some afterwards).
class FoldTracker {
 public:
  FoldTracker(const Eigen::MatrixX3d& mean, const RowMatrixX3i& triangles,
              const std::vector<std::uint8_t>& solved, const Eigen::MatrixXd& alpha,
              const Eigen::MatrixXd& modes)
      : mean_(mean), triangles_(triangles), triangles_at_(mean.rows()) {
    const Eigen::Index F = triangles.rows(), d = alpha.rows();
    rest_normals_ = Eigen::MatrixX3d::Zero(F, 3);  // zero: not tested
    for (Eigen::Index f = 0; f < F; ++f) {
      if (!(solved[triangles(f, 0)] && solved[triangles(f, 1)] && solved[triangles(f, 2)])) continue;
      rest_normals_.row(f) = normal(mean, f).transpose();
      for (int c = 0; c < 3; ++c) triangles_at_[triangles(f, c)].push_back(static_cast<int>(f));
    }
    for (Eigen::Index i = 0; i < d; ++i) {
      alphas_.push_back(alpha.row(i).transpose());
      shapes_.push_back(linear_shape(mean, modes, alphas_.back()));
    }
    folded_.assign(d, std::vector<std::uint8_t>(F, 0));
    tested_.assign(F, 0);
    for (size_t i = 0; i < shapes_.size(); ++i)  // one viseme's shape at a time: it stays in cache
      for (Eigen::Index f = 0; f < F; ++f) test(i, f);
  }

  long folds() const { return folds_; }

  // The corners of every folded triangle of any viseme (V: 1).
  std::vector<std::uint8_t> fold_corners() const {
    std::vector<std::uint8_t> corners(mean_.rows(), 0);
    for (const auto& viseme : folded_)
      for (size_t f = 0; f < viseme.size(); ++f)
        if (viseme[f])
          for (int c = 0; c < 3; ++c) corners[triangles_(static_cast<Eigen::Index>(f), c)] = 1;
    return corners;
  }

  // The vertices `moved` changed their rows of `modes` (3V × q): their shapes follow, and the triangles
  // around them are tested again, each once.
  void moved(const std::vector<int>& moved, const Eigen::MatrixXd& modes) {
    for (int v : moved)
      for (size_t i = 0; i < shapes_.size(); ++i)
        shapes_[i].row(v) = linear_shape_point(mean_, modes, alphas_[i], v).transpose();
    ++stamp_;
    for (int v : moved)
      for (int f : triangles_at_[v]) {
        if (tested_[f] == stamp_) continue;
        tested_[f] = stamp_;
        for (size_t i = 0; i < shapes_.size(); ++i) test(i, f);
      }
  }

 private:
  Eigen::Vector3d normal(const Eigen::MatrixX3d& x, Eigen::Index f) const {
    const Eigen::Vector3d a = x.row(triangles_(f, 0)), b = x.row(triangles_(f, 1)),
                          c = x.row(triangles_(f, 2));
    return (b - a).cross(c - a);
  }
  void test(size_t i, Eigen::Index f) {
    const Eigen::Vector3d rest = rest_normals_.row(f).transpose();
    const bool now = rest.squaredNorm() > 0 && rest.dot(normal(shapes_[i], f)) < 0;
    folds_ += static_cast<long>(now) - static_cast<long>(folded_[i][f]);
    folded_[i][f] = now;
  }

  const Eigen::MatrixX3d& mean_;
  const RowMatrixX3i& triangles_;
  std::vector<Eigen::VectorXd> alphas_;            // d: each viseme's α
  std::vector<std::vector<int>> triangles_at_;     // V: the tested triangles at each vertex
  Eigen::MatrixX3d rest_normals_;                  // F × 3, on the mean
  std::vector<Eigen::MatrixX3d> shapes_;           // d × (V × 3)
  std::vector<std::vector<std::uint8_t>> folded_;  // d × F
  std::vector<int> tested_;                        // F: the last update that tested the triangle
  int stamp_ = 0;
  long folds_ = 0;
};

// `marked` grown by `rings` rings of the mesh.
std::vector<std::uint8_t> grown(std::vector<std::uint8_t> marked,
                                const std::vector<std::vector<int>>& neighbours, int rings) {
  for (int ring = 0; ring < rings; ++ring) {
    std::vector<std::uint8_t> next = marked;
    for (size_t v = 0; v < marked.size(); ++v)
      if (marked[v])
        for (int u : neighbours[v]) next[u] = 1;
    marked = std::move(next);
  }
  return marked;
}

// One Jacobi step of Δu = 0 on the marked solved vertices' mode vectors (rows 3v..3v+2 of `modes`, 3 × q),
// over their solved neighbours, the moved ones reported to `folds`; returns how many moved.
long smooth_step(const std::vector<std::vector<int>>& neighbours, const std::vector<std::uint8_t>& solved,
                 const std::vector<std::uint8_t>& marked, double step, Eigen::MatrixXd* modes,
                 FoldTracker* folds) {
  std::vector<int> moved;
  for (size_t v = 0; v < marked.size(); ++v)
    if (marked[v] && solved[v]) moved.push_back(static_cast<int>(v));
  const Eigen::Index q = modes->cols();
  Eigen::MatrixXd moved_to(3 * static_cast<Eigen::Index>(moved.size()),
                           q);  // every average from before the step
  Eigen::MatrixXd average(3, q);
  size_t kept = 0;
  for (int v : moved) {
    average.setZero();
    int n = 0;
    for (int u : neighbours[v])
      if (solved[u]) average += modes->middleRows<3>(3 * static_cast<Eigen::Index>(u)), ++n;
    if (n == 0) continue;
    average /= static_cast<double>(n);
    const auto own = modes->middleRows<3>(3 * static_cast<Eigen::Index>(v));
    moved_to.middleRows<3>(3 * static_cast<Eigen::Index>(kept)) = own + step * (average - own);
    moved[kept++] = v;
  }
  moved.resize(kept);
  for (size_t j = 0; j < moved.size(); ++j)
    modes->middleRows<3>(3 * static_cast<Eigen::Index>(moved[j])) =
        moved_to.middleRows<3>(3 * static_cast<Eigen::Index>(j));
  folds->moved(moved, *modes);
  return static_cast<long>(moved.size());
}

// The vertices on the mesh's border (V: 1): the mouth's and the eyes' rims, the scan's edge and its holes.
// Averaged with neighbours on one side only, they would move off the rim. A vertex inside a manifold mesh
// has as many triangles as neighbours (a closed fan); one on a border has a neighbour more (or, where the
// mesh is not manifold, some other count: those stay too).
std::vector<std::uint8_t> border_vertices(const RowMatrixX3i& triangles,
                                          const std::vector<std::vector<int>>& neighbours) {
  std::vector<int> fan(neighbours.size(), 0);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int c = 0; c < 3; ++c) ++fan[triangles(f, c)];
  std::vector<std::uint8_t> border(neighbours.size(), 0);
  for (size_t v = 0; v < neighbours.size(); ++v) border[v] = fan[v] != static_cast<int>(neighbours[v].size());
  return border;
}

// The corners of the triangles of `mean` whose normal points against the sum of their corners' vertex
// normals (V: 1); returns how many.
long creased_corners(const Eigen::MatrixX3d& mean, const RowMatrixX3i& triangles,
                     std::vector<std::uint8_t>* corners) {
  const Eigen::MatrixX3d normals = vertex_normals(mean, triangles);
  corners->assign(mean.rows(), 0);
  long creased = 0;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d a = mean.row(triangles(f, 0)), b = mean.row(triangles(f, 1)),
                          c = mean.row(triangles(f, 2));
    const Eigen::Vector3d around =
        (normals.row(triangles(f, 0)) + normals.row(triangles(f, 1)) + normals.row(triangles(f, 2)))
            .transpose();
    if ((b - a).cross(c - a).dot(around) >= 0) continue;
    ++creased;
    for (int k = 0; k < 3; ++k) (*corners)[triangles(f, k)] = 1;
  }
  return creased;
}

}  // namespace

UnfoldResult unfold_mean(const RowMatrixX3i& triangles, const std::vector<std::vector<int>>& neighbours,
                         const UnfoldOptions& options, Eigen::MatrixX3d* mean) {
  if (static_cast<Eigen::Index>(neighbours.size()) != mean->rows())
    throw Error("unfold mean: " + std::to_string(mean->rows()) + " vertices and " +
                std::to_string(neighbours.size()) + " neighbour lists");
  if (!(options.step > 0 && options.step <= 1))
    throw Error("unfold mean: the step must be in (0, 1], not " + std::to_string(options.step));
  UnfoldResult r;
  const std::vector<std::uint8_t> on_border = border_vertices(triangles, neighbours);
  std::vector<std::uint8_t> corners;
  r.folded_before = r.folded_after = creased_corners(*mean, triangles, &corners);
  r.stop_reason = "rounds done";
  for (; r.rounds < options.rounds && r.folded_after > 0; ++r.rounds) {
    const std::vector<std::uint8_t> marked = grown(corners, neighbours, options.rings);
    const Eigen::MatrixX3d before = *mean;
    for (size_t v = 0; v < marked.size(); ++v) {
      if (!marked[v] || on_border[v] || neighbours[v].empty()) continue;
      Eigen::RowVector3d average = Eigen::RowVector3d::Zero();
      for (int u : neighbours[v]) average += before.row(u);
      average /= static_cast<double>(neighbours[v].size());
      mean->row(static_cast<Eigen::Index>(v)) +=
          options.step * (average - before.row(static_cast<Eigen::Index>(v)));
      ++r.smoothed;
    }
    r.folded_after = creased_corners(*mean, triangles, &corners);
  }
  if (r.folded_after == 0) r.stop_reason = "no fold left";
  return r;
}

UnfoldResult unfold_modes(const Eigen::MatrixX3d& mean, const RowMatrixX3i& triangles,
                          const std::vector<std::vector<int>>& neighbours,
                          const std::vector<std::uint8_t>& solved, const Eigen::MatrixXd& alpha,
                          const UnfoldOptions& options, Eigen::MatrixXd* modes) {
  const Eigen::Index V = mean.rows();
  if (modes->rows() != 3 * V || static_cast<Eigen::Index>(neighbours.size()) != V ||
      static_cast<Eigen::Index>(solved.size()) != V || alpha.cols() != modes->cols())
    throw Error("unfold modes: " + std::to_string(V) + " vertices with " + std::to_string(modes->rows()) +
                " mode rows, " + std::to_string(neighbours.size()) + " neighbour lists, " +
                std::to_string(solved.size()) + " solved flags and α of " + std::to_string(alpha.cols()) +
                " columns for " + std::to_string(modes->cols()) + " modes");
  if (!(options.step > 0 && options.step <= 1))
    throw Error("unfold modes: the step must be in (0, 1], not " + std::to_string(options.step));
  UnfoldResult r;
  FoldTracker folds(mean, triangles, solved, alpha, *modes);
  r.folded_before = r.folded_after = folds.folds();
  r.stop_reason = "rounds done";
  for (; r.rounds < options.rounds && folds.folds() > 0; ++r.rounds) {
    r.smoothed += smooth_step(neighbours, solved, grown(folds.fold_corners(), neighbours, options.rings),
                              options.step, modes, &folds);
    r.folded_after = folds.folds();
  }
  if (r.folded_after == 0) r.stop_reason = "no fold left";
  return r;
}

}  // namespace dh
