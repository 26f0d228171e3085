// Shared by the engine tests: a deterministic procedural face model (no files needed), renderer options
// with validation forced on, and a guard that fails a test on any validation message it caused.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "common/dense_model.h"
#include "gpu_context.h"
#include "formats/mesh_io.h"
#include "headless_renderer.h"

namespace dh::test {

// A height-field "face" (x right, y up, looking along +z, mm): an ellipsoidal cap with a nose and lips,
// 3 modes that only move the lower face: 0 "jaw" (down and back below y = -30), 1 "smile" (mouth corners),
// 2 "pucker" (lips forward). The texture draws skin, red lips and dark brows so a wrong UV shows.
inline DenseModel make_test_face(int nx = 56, int ny = 72) {
  DenseModel m;
  const int V = (nx + 1) * (ny + 1);
  m.mean.positions.resize(V, 3);
  m.mean.uvs.resize(V, 2);
  m.position_modes = Eigen::MatrixXf::Zero(3 * V, 3);
  auto g = [](double x, double y, double sx, double sy) { return std::exp(-(x * x) / (sx * sx) - (y * y) / (sy * sy)); };
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const int v = j * (nx + 1) + i;
      const double x = -70.0 + 140.0 * i / nx, y = -95.0 + 190.0 * j / ny;
      const double cap = std::sqrt(std::max(0.0, 1.0 - (x / 78) * (x / 78) - (y / 102) * (y / 102)));
      const double z = 60.0 * cap + 18.0 * g(x, y - 5, 10, 24) + 5.0 * g(x, y + 45, 24, 7);
      m.mean.positions.row(v) << float(x), float(y), float(z);
      m.mean.uvs.row(v) << float((x + 70) / 140), float((95 - y) / 190);
      const double below = std::clamp((-30.0 - y) / 30.0, 0.0, 1.0);  // 0 above y = -30, 1 below -60
      const double jaw = below * below * (3 - 2 * below) * g(x, 0, 45, 1e9);
      m.position_modes(3 * v + 1, 0) = float(-14.0 * jaw);
      m.position_modes(3 * v + 2, 0) = float(-4.0 * jaw);
      const double corner = g(std::abs(x) - 24, y + 45, 11, 11);
      m.position_modes(3 * v + 0, 1) = float((x > 0 ? 6.0 : -6.0) * corner);
      m.position_modes(3 * v + 1, 1) = float(5.0 * corner);
      m.position_modes(3 * v + 2, 2) = float(9.0 * g(x, y + 45, 18, 10));
    }
  m.mean.triangles.resize(2 * nx * ny, 3);
  int f = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      m.mean.triangles.row(f++) << a, b, d;  // counter-clockwise seen from +z
      m.mean.triangles.row(f++) << a, d, c;
    }
  Image& t = m.mean.texture;
  t.width = t.height = 128;
  t.channels = 3;
  t.pixels.resize(128 * 128 * 3);
  for (int r = 0; r < 128; ++r)
    for (int c = 0; c < 128; ++c) {
      const double x = -70.0 + 140.0 * (c + 0.5) / 128, y = 95.0 - 190.0 * (r + 0.5) / 128;
      double red = 225, green = 180, blue = 155;
      const double lips = g(x, y + 45, 20, 6);
      const double brows = g(std::abs(x) - 28, y - 38, 16, 3.5);
      red = red * (1 - brows) + 70 * brows, green = green * (1 - brows) + 50 * brows, blue = blue * (1 - brows) + 40 * brows;
      red = red * (1 - lips) + 180 * lips, green = green * (1 - lips) + 70 * lips, blue = blue * (1 - lips) + 75 * lips;
      uint8_t* p = &t.pixels[(r * 128 + c) * 3];
      p[0] = uint8_t(red), p[1] = uint8_t(green), p[2] = uint8_t(blue);
    }
  m.mode_names = {"jaw", "smile", "pucker"};
  m.sigma = Eigen::VectorXd::Ones(3);
  m.explained_variance = Eigen::VectorXd::Constant(3, 1.0 / 3);
  return m;
}

inline GpuContextOptions test_gpu_options() {
  GpuContextOptions o;
  o.validation = true;
  o.require_validation = true;  // a run without the layer would prove nothing
  o.log = [](const std::string&) {};
  return o;
}

inline HeadlessOptions test_render_options(int width, int height) {
  HeadlessOptions o;
  o.width = width;
  o.height = height;
  o.gpu = test_gpu_options();
  return o;
}

// Counts process-wide validation messages from construction to check(); destroy the Vulkan objects first
// so leaks reported at vkDestroyDevice are included.
class ValidationGuard {
 public:
  ValidationGuard() : start_(validation_totals()) {}
  void check() const {
    const ValidationCounts now = validation_totals();
    for (size_t i = start_.messages.size(); i < now.messages.size(); ++i) MESSAGE(now.messages[i]);
    CHECK(now.errors - start_.errors == 0);
    CHECK(now.warnings - start_.warnings == 0);
  }

 private:
  ValidationCounts start_;
};

// Compares `actual` (8-bit RGB) with the golden image at `golden`; DENSEHEAD_UPDATE_GOLDEN=1 rewrites it
// (on purpose: review the new image). On a mismatch writes NAME_actual.png and NAME_diff.png (|Δ| × 8)
// into `output_dir`. Tolerance: rasterisation and float differences between Vulkan implementations move
// edge pixels by a little; a wrong UV, light, normal, camera or part changes many pixels by a lot.
inline void check_golden(const Image& actual, const std::filesystem::path& golden, const std::filesystem::path& output_dir,
                         const std::string& name) {
  if (std::getenv("DENSEHEAD_UPDATE_GOLDEN")) {
    write_png(golden, actual);
    MESSAGE("golden image rewritten: " << golden);
  }
  REQUIRE_MESSAGE(std::filesystem::exists(golden), "missing " << golden << " (run with DENSEHEAD_UPDATE_GOLDEN=1)");
  const Image expected = read_image(golden);
  REQUIRE(expected.width == actual.width);
  REQUIRE(expected.height == actual.height);
  REQUIRE(expected.channels == 3);
  Image diff = actual;
  double sum = 0;
  size_t large = 0;
  const size_t n = size_t(actual.width) * actual.height;
  for (size_t i = 0; i < n * 3; ++i) {
    const int d = std::abs(int(actual.pixels[i]) - int(expected.pixels[i]));
    diff.pixels[i] = static_cast<uint8_t>(std::min(255, d * 8));
    sum += d;
    large += d > 24;
  }
  const double mean = sum / double(n * 3);
  INFO(name, ": mean |diff| = ", mean, "/255, channels off by > 24: ", large);
  const bool ok = mean < 1.0 && large < n * 3 / 200;
  if (!ok) {
    write_png(output_dir / (name + "_actual.png"), actual);
    write_png(output_dir / (name + "_diff.png"), diff);
    MESSAGE("wrote " << name << "_actual.png and " << name << "_diff.png into " << output_dir);
  }
  CHECK(ok);
}

}  // namespace dh::test
