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

  int vertex_count() const { return mean.vertex_count(); }
  int mode_count() const { return static_cast<int>(position_modes.cols()); }
};

}  // namespace dh
