// Harmonic extension over a mesh's edge graph (see harmonic_extension.h).
#include "common/harmonic_extension.h"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <string>

#include "common/error.h"
#include "common/mesh_adjacency.h"

namespace dh {
namespace {

// The plain fill (λ = 0) is singular on a part of the mesh whose vertices are all unknown: nothing fixes
// its level. Floods from the known vertices along the edges and names how many unknowns it cannot reach.
void check_every_part_touches_known(const std::vector<std::vector<int>>& neighbours,
                                    const std::vector<std::uint8_t>& known, const std::vector<int>& unknown) {
  std::vector<std::uint8_t> reached(known.begin(), known.end());
  std::vector<int> stack;
  for (size_t v = 0; v < known.size(); ++v)
    if (known[v]) stack.push_back(static_cast<int>(v));
  while (!stack.empty()) {
    const int v = stack.back();
    stack.pop_back();
    for (int w : neighbours[v])
      if (!reached[w]) reached[w] = 1, stack.push_back(w);
  }
  long cut_off = 0;
  for (size_t v = 0; v < known.size(); ++v) cut_off += unknown[v] >= 0 && !reached[v];
  if (cut_off > 0)
    throw Error("harmonic extension: " + std::to_string(cut_off) +
                " unknown vertices lie in parts of the mesh with no known vertex (the plain fill has nothing to "
                "hold them; a decay length would give them 0)");
}

}  // namespace

void extend_harmonically(const RowMatrixX3i& triangles, const std::vector<std::uint8_t>& known,
                         const RowMatrixX3f* positions, const HarmonicExtensionOptions& options,
                         Eigen::MatrixXd* values) {
  const Eigen::Index V = values->rows();
  if (static_cast<Eigen::Index>(known.size()) != V || (positions && positions->rows() != V))
    throw Error("harmonic extension: " + std::to_string(V) + " rows of values, " + std::to_string(known.size()) +
                " known flags" + (positions ? " and " + std::to_string(positions->rows()) + " positions" : ""));
  if (triangles.size() > 0 && (triangles.minCoeff() < 0 || triangles.maxCoeff() >= V))
    throw Error("harmonic extension: a triangle names a vertex outside 0.." + std::to_string(V - 1));
  if (options.decay_length_mm > 0 && !positions)
    throw Error("harmonic extension: a decay length needs the vertices' positions");
  std::vector<int> unknown(V, -1);
  int u = 0;
  for (Eigen::Index v = 0; v < V; ++v)
    if (!known[v]) unknown[v] = u++;
  if (u == 0) return;
  const double lambda = options.decay_length_mm > 0 ? 1.5 / (options.decay_length_mm * options.decay_length_mm) : 0;
  const std::vector<std::vector<int>> neighbours = vertex_neighbours(triangles, V);
  if (lambda == 0) check_every_part_touches_known(neighbours, known, unknown);
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(u, values->cols());
  for (Eigen::Index v = 0; v < V; ++v) {
    if (unknown[v] < 0) continue;
    double diagonal = lambda;
    for (int w : neighbours[v]) {
      // 1/|e|²: the Laplacian's scale in mm⁻² whatever the tessellation (a zero-length edge counts as 1 µm).
      const double weight =
          positions ? 1.0 / std::max(1e-6, static_cast<double>((positions->row(v) - positions->row(w)).squaredNorm())) : 1.0;
      diagonal += weight;
      if (unknown[w] >= 0) entries.emplace_back(unknown[v], unknown[w], -weight);
      else rhs.row(unknown[v]) += weight * values->row(w);
    }
    entries.emplace_back(unknown[v], unknown[v], diagonal);
  }
  Eigen::SparseMatrix<double> A(u, u);
  A.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
  if (solver.info() != Eigen::Success)
    throw Error("harmonic extension: the system over " + std::to_string(u) + " unknown vertices does not factorise");
  const Eigen::MatrixXd x = solver.solve(rhs);
  if (!x.allFinite()) throw Error("harmonic extension: the solve over " + std::to_string(u) + " vertices is not finite");
  for (Eigen::Index v = 0; v < V; ++v)
    if (unknown[v] >= 0) values->row(v) = x.row(unknown[v]);
}

}  // namespace dh
