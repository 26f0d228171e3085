// DenseModel: the animated dense head (paper §4), what `densehead build` writes to model.glb and what the
// engine plays. A dense shape is  x = mean + Σ_k α_k Δ_k  (paper eq. 3) with α the same coefficients as the
// sparse model's (α ~ N(0, σ_k²)).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/mesh.h"
#include "common/sparse_model.h"

namespace dh {

// A part of the head beside the scanned face (issue 14): the mouth cavity, the teeth, the eyeballs, the
// patches that close the scan's holes. Each is blended like the face, x = mean + Σ_k α_k Δ_k with the
// face's α: a part that moves rigidly with the jaw has Δ_k = the jaw's linearised motion at its vertices
// (head_parts.h), one fixed to the head has Δ_k = 0. So the engine has one blend for everything.
struct ModelPart {
  std::string name;                 // "mouth_cavity", "upper_teeth", "lower_teeth", "eyes", "hole_patches"
  Mesh mesh;                        // positions (mm, the mean shape), triangles, normals; no texture
  RowMatrixX3f albedo;              // V × 3 linear RGB of each vertex (the face's skin is its texture instead)
  Eigen::MatrixXf position_modes;   // 3V × q, like DenseModel::position_modes
  Eigen::MatrixXf normal_modes;     // 3V × q (glTF NORMAL targets), or 0 columns
  // Vertices that are face vertices (a patch's border is the hole's rim): face_vertex[v] = the face vertex
  // whose mean and modes part vertex v copies, −1 for a vertex of the part's own. Empty = none. The engine
  // draws such a vertex as the face's, so the seam is exact and shaded across.
  std::vector<int> face_vertex;

  int vertex_count() const { return mesh.vertex_count(); }
};

struct DenseModel {
  Mesh mean;                        // V vertices: positions (mm), normals, UVs, texture
  Eigen::MatrixXf position_modes;   // 3V × q: Δ_k, displacement per unit of α_k (x0 y0 z0 x1 …, mm)
  Eigen::MatrixXf normal_modes;     // 3V × q: normal deltas (glTF NORMAL targets), or 0 columns
  std::vector<std::string> mode_names;  // q, e.g. "mode1"
  Eigen::VectorXd sigma;                // q, standard deviation of α_k
  Eigen::VectorXd explained_variance;   // q, fraction of variance (sparse stage)
  std::vector<std::pair<std::string, Eigen::VectorXd>> visemes;  // label -> α (q)
  std::optional<SparseModel> sparse;    // the sparse model it was built from, when known
  std::string units = "mm";
  std::vector<ModelPart> parts;         // mouth interior, eyes, hole patches (head_parts.h); may be empty

  int vertex_count() const { return mean.vertex_count(); }
  int mode_count() const { return static_cast<int>(position_modes.cols()); }
};

}  // namespace dh
