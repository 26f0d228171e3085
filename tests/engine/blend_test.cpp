// GPU blend and normals against CPU references, on lavapipe with validation on.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "common/error.h"
#include "common/mesh_normals.h"
#include "dense_blender.h"
#include "engine_test_support.h"

using namespace dh;

namespace {
// CPU reference of the blend: the same sum in double.
std::vector<float> blend_positions_cpu(const BlendGeometry& g, std::span<const float> alpha) {
  const size_t n3 = 3 * static_cast<size_t>(g.vertex_count);
  std::vector<float> out(n3);
  for (size_t i = 0; i < n3; ++i) {
    double x = g.mean[i];
    for (int k = 0; k < g.mode_count; ++k) x += double(alpha[k]) * g.modes[k * n3 + i];
    out[i] = static_cast<float>(x);
  }
  return out;
}

// CPU reference of the GPU normals: the library's area-weighted vertex normals (mesh_normals.h), with the
// shader's fallback for a vertex in no triangle, (0, 0, 1).
std::vector<float> vertex_normals_cpu(int vertex_count, std::span<const float> p,
                                      std::span<const std::int32_t> triangles) {
  const RowMatrixX3f positions = Eigen::Map<const RowMatrixX3f>(p.data(), vertex_count, 3);
  const RowMatrixX3i tris =
      Eigen::Map<const RowMatrixX3i>(triangles.data(), static_cast<Eigen::Index>(triangles.size() / 3), 3);
  RowMatrixX3f n = vertex_normals(positions, tris);
  for (int v = 0; v < vertex_count; ++v)
    if (n.row(v).isZero(0)) n.row(v) << 0, 0, 1;
  return std::vector<float>(n.data(), n.data() + n.size());
}

// Blend and normals, as the frame loop records them.
void record(const DenseBlender& blender, VkCommandBuffer cmd, std::span<const float> alpha) {
  blender.record_blend(cmd, alpha);
  blender.record_normals(cmd);
}

float extent_of(const DenseModel& m) {
  return (m.mean.positions.colwise().maxCoeff() - m.mean.positions.colwise().minCoeff()).maxCoeff();
}
double angle_deg(const float* a, const float* b) {
  const double d = double(a[0]) * b[0] + double(a[1]) * b[1] + double(a[2]) * b[2];
  const double na = std::sqrt(double(a[0]) * a[0] + double(a[1]) * a[1] + double(a[2]) * a[2]);
  const double nb = std::sqrt(double(b[0]) * b[0] + double(b[1]) * b[1] + double(b[2]) * b[2]);
  return std::acos(std::clamp(d / (na * nb), -1.0, 1.0)) * 180.0 / M_PI;
}
}  // namespace

TEST_CASE("GPU blend equals the CPU reference and GPU normals equal CPU normals") {
  test::ValidationGuard guard;
  {
    // Random dense modes on top of the test face (all vertices move), several coefficient vectors.
    DenseModel model = test::make_test_face();
    std::mt19937 rng(7);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    model.position_modes.conservativeResize(Eigen::NoChange, 8);
    for (int k = 3; k < 8; ++k)
      for (int i = 0; i < model.position_modes.rows(); ++i) model.position_modes(i, k) = 2.0f * normal(rng);
    const float extent = extent_of(model);
    GpuContext ctx(test::test_gpu_options());
    CHECK(ctx.validation_enabled());
    const ModelGeometry combined = model_geometry(model);
    const BlendGeometry geometry = blend_geometry(combined);
    DenseBlender blender(ctx, geometry);
    for (int trial = 0; trial < 3; ++trial) {
      std::vector<float> alpha(8);
      for (float& a : alpha) a = trial == 0 ? 0.0f : 1.5f * normal(rng);
      ctx.submit_and_wait([&](VkCommandBuffer cmd) { record(blender, cmd, alpha); });
      const std::vector<float> gpu = blender.read_positions();
      const std::vector<float> cpu = blend_positions_cpu(geometry, alpha);
      REQUIRE(gpu.size() == cpu.size());
      float max_diff = 0;
      for (size_t i = 0; i < gpu.size(); ++i) max_diff = std::max(max_diff, std::abs(gpu[i] - cpu[i]));
      INFO("trial ", trial, " max |gpu - cpu| = ", max_diff, " mm, extent ", extent, " mm");
      CHECK(max_diff < 1e-5f * extent);
      if (trial == 0) CHECK(max_diff == 0.0f);  // α = 0 gives exactly the mean

      const std::vector<float> gpu_n = blender.read_normals();
      const std::vector<float> cpu_n = vertex_normals_cpu(model.vertex_count(), gpu, geometry.triangles);
      double worst = 0;
      for (int v = 0; v < model.vertex_count(); ++v) worst = std::max(worst, angle_deg(&gpu_n[3 * v], &cpu_n[3 * v]));
      INFO("worst normal angle ", worst, " deg");
      CHECK(worst < 0.1);
    }
  }
  guard.check();
}

TEST_CASE("vertex->face adjacency lists every incident face once") {
  const DenseModel model = test::make_test_face(4, 3);
  const ModelGeometry combined = model_geometry(model);
  const BlendGeometry g = blend_geometry(combined);
  const VertexFaceAdjacency adj = vertex_face_adjacency(g.vertex_count, g.triangles);
  REQUIRE(adj.offsets.size() == size_t(g.vertex_count + 1));
  CHECK(adj.offsets.back() == g.triangles.size());
  for (int v = 0; v < g.vertex_count; ++v)
    for (uint32_t i = adj.offsets[v]; i < adj.offsets[v + 1]; ++i) {
      const uint32_t f = adj.faces[i];
      CHECK((g.triangles[3 * f] == v || g.triangles[3 * f + 1] == v || g.triangles[3 * f + 2] == v));
    }
  // Interior vertex of a regular grid with this diagonal pattern: 6 incident triangles.
  const int interior = 1 * 5 + 1;
  CHECK(adj.offsets[interior + 1] - adj.offsets[interior] == 6);
}

TEST_CASE("GPU normals are area weighted") {
  test::ValidationGuard guard;
  {
    // Vertex 0 shared by a big triangle tilted one way and a tiny one tilted the other: the area-weighted
    // normal leans to the big one.
    const std::vector<float> mean = {0, 0, 0, 10, 0, 10, 0, 10, 0, -0.1f, 0, 0.1f};
    const std::vector<std::int32_t> tris = {0, 1, 2, 0, 2, 3};
    BlendGeometry g;
    g.vertex_count = 4;
    g.mode_count = 0;
    g.mean = mean;
    g.triangles = tris;
    GpuContext ctx(test::test_gpu_options());
    DenseBlender blender(ctx, g);
    ctx.submit_and_wait([&](VkCommandBuffer cmd) { record(blender, cmd, {}); });
    const std::vector<float> n = blender.read_normals();
    const std::vector<float> ref = vertex_normals_cpu(4, mean, tris);
    CHECK(angle_deg(&n[0], &ref[0]) < 0.1);
    const float big[3] = {-0.70710678f, 0.0f, 0.70710678f};  // normal of triangle (0,1,2)
    CHECK(angle_deg(&n[0], big) < 2.0);
  }
  guard.check();
}

TEST_CASE("a coefficient vector of the wrong length is refused") {
  test::ValidationGuard guard;
  {
    const DenseModel model = test::make_test_face(8, 8);
    GpuContext ctx(test::test_gpu_options());
    const ModelGeometry combined = model_geometry(model);
    DenseBlender blender(ctx, blend_geometry(combined));
    const std::vector<float> alpha(2, 0.0f);
    CHECK_THROWS_WITH_AS(ctx.submit_and_wait([&](VkCommandBuffer cmd) { record(blender, cmd, alpha); }),
                         doctest::Contains("2 coefficients for a model with 3 modes"), dh::Error);
  }
  guard.check();
}
