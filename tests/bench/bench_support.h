// What the render benchmarks share (bench_render, bench_play): the median, and a real textured head scan with
// smooth random modes, as the sample model is to the engine (same vertex count order, texture, mode count).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <vector>

#include "common/dense_model.h"
#include "formats/mesh_io.h"

namespace dh::bench {

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Lee Perry-Smith scan scaled to mm (×25: ~200 mm tall) with q smooth random modes: each a sum of three
// Gaussian bumps (σ 15 mm, a few mm high) in random directions.
inline DenseModel sample_like_model(int q) {
  DenseModel m;
  m.mean = read_gltf_mesh(std::filesystem::path(DENSEHEAD_TEST_DATA_DIR) / "leeperrysmith/LeePerrySmith.glb");
  m.mean.positions *= 25.0f;
  if (m.mean.texture.empty()) {  // the colour map ships beside the .glb...
    m.mean.texture = read_image(std::filesystem::path(DENSEHEAD_TEST_DATA_DIR) / "leeperrysmith/Map-COL.jpg");
    // ...for UVs in the OpenGL convention (three.js loads it with flipY), not glTF's top-down one.
    m.mean.uvs.col(1) = (1.0f - m.mean.uvs.col(1).array()).matrix();
  }
  const int V = m.vertex_count();
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> pick(0, V - 1);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  m.position_modes = Eigen::MatrixXf::Zero(3 * V, q);
  for (int k = 0; k < q; ++k)
    for (int b = 0; b < 3; ++b) {
      const Eigen::Vector3f c = m.mean.positions.row(pick(rng)).transpose();
      const Eigen::Vector3f dir = Eigen::Vector3f(normal(rng), normal(rng), normal(rng)).normalized() * 4.0f;
      for (int v = 0; v < V; ++v) {
        const float d2 = (m.mean.positions.row(v).transpose() - c).squaredNorm();
        m.position_modes.block<3, 1>(3 * v, k) += dir * std::exp(-d2 / (2 * 15.0f * 15.0f));
      }
    }
  for (int k = 0; k < q; ++k) m.mode_names.push_back("mode" + std::to_string(k + 1));
  m.sigma = Eigen::VectorXd::Ones(q);
  m.explained_variance = Eigen::VectorXd::Constant(q, 1.0 / q);
  return m;
}

}  // namespace dh::bench
