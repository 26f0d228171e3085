// Shared by the head-part tests (one process each): the bundled sample built once per process, and the
// measures the tests read it by (blend a part, the mouth fully open, background pixels enclosed by the face,
// pixels of a marker colour, a point inside a closed mesh).
#pragma once

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "common/front_view.h"
#include "common/mesh_boundary.h"
#include "common/surface_distance.h"
#include "dense/built_sample.h"
#include "engine/engine_test_support.h"
#include "model_geometry.h"
#include "srgb_image.h"

namespace dh::test {

inline const BuiltSample& sample() {
  static const BuiltSample s = [] {
    BuildOptions o;
    o.leave_one_out = false;
    o.mouth_openings = false;
    return build_sample(sample_synth_options("apfel", true, 1200), o);
  }();
  return s;
}
inline const DenseModel& model() { return sample().build.model; }
inline const HeadPartsResult& parts() { return sample().build.parts; }

inline std::filesystem::path output_dir() {
  const std::filesystem::path dir = std::filesystem::path(DENSEHEAD_TEST_OUTPUT_DIR) / "head";
  std::filesystem::create_directories(dir);
  return dir;
}

inline const ModelPart& part(const DenseModel& m, const std::string& name) {
  for (const ModelPart& p : m.parts)
    if (p.name == name) return p;
  FAIL("the model has no part " << name);
  throw 0;
}

// Row-major V × 3 shape of a linear shape (mean V × 3, modes 3V × q) at α.
inline RowMatrixX3f blend(const RowMatrixX3f& mean, const Eigen::MatrixXf& modes, const Eigen::VectorXf& alpha) {
  const Eigen::VectorXf d = modes * alpha;
  return mean + Eigen::Map<const RowMatrixX3f>(d.data(), mean.rows(), 3);
}

inline Eigen::VectorXf along_mode(const DenseModel& m, int k, double sigmas) {
  Eigen::VectorXf a = Eigen::VectorXf::Zero(m.mode_count());
  a[k] = static_cast<float>(sigmas * m.sigma[k]);
  return a;
}

// Mode 1 at the extreme (±3σ) where the chin goes down: the mouth fully open.
inline Eigen::VectorXf mouth_open(const DenseModel& m) {
  const JawMotion& jaw = *parts().jaw;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();  // the model's convention (glTF): y up
  double chin_down = 0;
  for (int v : jaw.chin_vertices) chin_down -= up.dot(m.position_modes.block<3, 1>(3 * v, 0).cast<double>());
  return along_mode(m, 0, chin_down > 0 ? 3.0 : -3.0);
}

// Background pixels (coverage < ½) that no path of background pixels joins to the image's border: holes
// in the face's silhouette.
inline int enclosed_background(const FrameImages& f) {
  const int W = f.width, H = f.height;
  std::vector<std::uint8_t> reached(size_t(W) * H, 0);
  std::vector<int> stack;
  auto background = [&](int i) { return f.rgba[4 * size_t(i) + 3] < 0.5f; };
  for (int x = 0; x < W; ++x) stack.push_back(x), stack.push_back((H - 1) * W + x);
  for (int y = 0; y < H; ++y) stack.push_back(y * W), stack.push_back(y * W + W - 1);
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    if (reached[i] || !background(i)) continue;
    reached[i] = 1;
    const int x = i % W, y = i / W;
    if (x > 0) stack.push_back(i - 1);
    if (x + 1 < W) stack.push_back(i + 1);
    if (y > 0) stack.push_back(i - W);
    if (y + 1 < H) stack.push_back(i + W);
  }
  int enclosed = 0;
  for (int i = 0; i < W * H; ++i) enclosed += background(i) && !reached[i];
  return enclosed;
}

// Pixels whose colour is the marker `channel` (0 red, 1 green, 2 blue) and nothing else, within a square of
// `half` pixels around `centre` (the whole image when half < 0).
inline int marked_pixels(const FrameImages& f, int channel, glm::vec2 centre = {0, 0}, int half = -1) {
  int count = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      if (half >= 0 && (std::abs(x - int(centre.x)) > half || std::abs(y - int(centre.y)) > half)) continue;
      const float* p = &f.rgba[4 * (size_t(y) * f.width + x)];
      const float c = p[channel], others = p[0] + p[1] + p[2] - c;
      count += c > 0.02f && c > 4 * others;
    }
  return count;
}

inline glm::vec2 pixel_of(const HeadlessRenderer& r, const Eigen::Vector3d& p, int width, int height) {
  const glm::vec4 clip = r.camera().proj * r.camera().view * glm::vec4(float(p.x()), float(p.y()), float(p.z()), 1.0f);
  return {(clip.x / clip.w * 0.5f + 0.5f) * width, (clip.y / clip.w * 0.5f + 0.5f) * height};
}

// Ray parity along a direction no mesh edge of ours lines up with: inside a closed mesh or not.
inline bool inside_closed_mesh(const RowMatrixX3f& x, const RowMatrixX3i& triangles, const Eigen::Vector3f& p) {
  const Eigen::Vector3f d = Eigen::Vector3f(1.0f, 0.0137f, 0.0071f).normalized();
  int crossings = 0;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3f a = x.row(triangles(f, 0)), b = x.row(triangles(f, 1)), c = x.row(triangles(f, 2));
    const Eigen::Vector3f e1 = b - a, e2 = c - a, h = d.cross(e2);
    const float det = e1.dot(h);
    if (std::abs(det) < 1e-12f) continue;
    const Eigen::Vector3f s = p - a;
    const float u = s.dot(h) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3f qv = s.cross(e1);
    const float v = d.dot(qv) / det;
    if (v < 0 || u + v > 1) continue;
    crossings += e2.dot(qv) / det > 0;
  }
  return crossings % 2 == 1;
}

}  // namespace dh::test
