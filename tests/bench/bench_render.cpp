// bench_render: speed of the Vulkan engine (lavapipe here; any GPU the device picks elsewhere).
//   1. sample-like model (textured Lee Perry-Smith scan, 9.3k vertices, 7 random smooth modes) at 1280×720:
//      blend + normals + render per frame without readback (target ≥ 120 frames/s on lavapipe), and with
//      readback + EXR writing.
//   2. synthetic 1 M vertices × 64 modes: blend time per frame (GPU timestamps) and achieved bandwidth,
//      next to vkCmdCopyBuffer of the same bytes in the same run (target ≥ 50 % of the copy).
// Medians over the repetitions. Usage:
//   bench_render [--frames N] [--reps R] [--vertices V] [--modes Q] [--no-big] [--png OUT.png]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>
#include <unistd.h>

#include "dense_blender.h"
#include "formats/exr_io.h"
#include "formats/mesh_io.h"
#include "gpu_context.h"
#include "headless_renderer.h"
#include "srgb_image.h"
#include "vk_check.h"

using namespace dh;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Lee Perry-Smith scan scaled to mm (×25: ~200 mm tall) with q smooth random modes: each a sum of three
// Gaussian bumps (σ 15 mm, a few mm high) in random directions.
DenseModel sample_like_model(int q) {
  DenseModel m;
  m.mean = read_gltf_mesh(fs::path(DENSEHEAD_SHARED_DATA_DIR) / "leeperrysmith/LeePerrySmith.glb");
  m.mean.positions *= 25.0f;
  if (m.mean.texture.empty()) {  // the colour map ships beside the .glb...
    m.mean.texture = read_image(fs::path(DENSEHEAD_SHARED_DATA_DIR) / "leeperrysmith/Map-COL.jpg");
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
  return m;
}

std::vector<float> alpha_at(int frame, int q) {
  std::vector<float> a(q);
  for (int k = 0; k < q; ++k) a[k] = 1.5f * std::sin(0.13f * frame * (k + 1) + k);
  return a;
}

struct Timestamps {
  const GpuContext& ctx;
  VkQueryPool pool = VK_NULL_HANDLE;
  explicit Timestamps(const GpuContext& c) : ctx(c) {
    auto info = vk_info<VkQueryPoolCreateInfo>(VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO);
    info.queryType = VK_QUERY_TYPE_TIMESTAMP;
    info.queryCount = 2;
    VK_CHECK(vkCreateQueryPool(ctx.device(), &info, nullptr, &pool));
  }
  ~Timestamps() { vkDestroyQueryPool(ctx.device(), pool, nullptr); }
  // GPU milliseconds of what `record` records (wall clock around submit+wait when no timestamps).
  template <class F>
  double measure(F&& record) {
    const auto t0 = Clock::now();
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
      vkCmdResetQueryPool(cmd, pool, 0, 2);
      vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, pool, 0);
      record(cmd);
      vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, pool, 1);
    });
    const double wall = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (ctx.timestamp_period_ns() <= 0) return wall;
    uint64_t ticks[2];
    VK_CHECK(vkGetQueryPoolResults(ctx.device(), pool, 0, 2, sizeof ticks, ticks, sizeof(uint64_t),
                                   VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    return double(ticks[1] - ticks[0]) * ctx.timestamp_period_ns() * 1e-6;
  }
};

}  // namespace

int main(int argc, char** argv) {
  int frames = 240, reps = 15, big_vertices = 1000000, big_modes = 64;
  bool big = true, sample = true;
  std::string png;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--frames") frames = std::atoi(next().c_str());
    else if (a == "--reps") reps = std::atoi(next().c_str());
    else if (a == "--vertices") big_vertices = std::atoi(next().c_str());
    else if (a == "--modes") big_modes = std::atoi(next().c_str());
    else if (a == "--no-big") big = false;
    else if (a == "--no-sample") sample = false;
    else if (a == "--png") png = next();
    else {
      std::fprintf(stderr, "usage: bench_render [--frames N] [--reps R] [--vertices V] [--modes Q] [--no-big] [--no-sample] [--png OUT]\n");
      return 2;
    }
  }
  try {
    std::printf("bench_render: medians; GPU times from timestamps where the device has them\n\n");
    // ---- 1. sample-like model at 1280×720 ------------------------------------------------------------
    if (sample) {
    const DenseModel model = sample_like_model(7);
    HeadlessOptions options;
    options.width = 1280;
    options.height = 720;
    HeadlessRenderer renderer(model, options);
    std::printf("device: %s, %dx MSAA\n", renderer.context().device_description().c_str(), int(renderer.samples()));
    for (int f = 0; f < 5; ++f) renderer.render_without_readback(alpha_at(f, 7));  // warm-up
    std::vector<double> no_readback;
    for (int f = 0; f < frames; ++f) {
      const auto t0 = Clock::now();
      renderer.render_without_readback(alpha_at(f, 7));
      no_readback.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    const fs::path exr_dir = fs::temp_directory_path() / ("bench_render_" + std::to_string(::getpid()));
    fs::create_directories(exr_dir);
    std::vector<double> with_exr, readback_only;
    const int exr_frames = std::max(10, frames / 8);
    for (int f = 0; f < exr_frames; ++f) {
      const auto t0 = Clock::now();
      FrameImages img = renderer.render(alpha_at(f, 7));
      const auto t1 = Clock::now();
      ExrFrame e;
      e.width = img.width;
      e.height = img.height;
      e.rgba = std::move(img.rgba);
      e.depth = std::move(img.distance);
      e.normal = std::move(img.normal);
      e.frame_index = f;
      e.coefficients = alpha_at(f, 7);
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05d.exr", f);
      write_exr(exr_dir / name, e);
      readback_only.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      with_exr.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    if (!png.empty()) write_png(png, srgb8_image(renderer.render(std::vector<float>(7, 0.0f)), false, 0.02f));
    fs::remove_all(exr_dir);
    std::printf("\n| sample-like model (%d vertices, %d triangles, 7 modes), 1280x720 | ms/frame | frames/s |\n",
                model.vertex_count(), model.mean.triangle_count());
    std::printf("|---|---:|---:|\n");
    std::printf("| blend + normals + render, no readback (%d frames) | %.2f | %.1f |\n", frames, median(no_readback),
                1000.0 / median(no_readback));
    std::printf("| ... + readback (%d frames) | %.2f | %.1f |\n", exr_frames, median(readback_only),
                1000.0 / median(readback_only));
    std::printf("| ... + readback + EXR write (ZIP) | %.2f | %.1f |\n", median(with_exr), 1000.0 / median(with_exr));
    }

    // ---- 2. synthetic 1 M × 64 blend vs a plain copy -------------------------------------------------
    if (big) {
      GpuContextOptions gpu;
      gpu.log = [](const std::string&) {};
      GpuContext ctx(gpu);
      std::vector<float> mean(3 * size_t(big_vertices));
      for (size_t i = 0; i < mean.size(); ++i) mean[i] = float(i % 997);
      BlendGeometry g;
      g.vertex_count = big_vertices;
      g.mode_count = big_modes;
      g.mean = mean;  // modes: filled on the GPU (no 768 MB host upload)
      DenseBlender blender(ctx, g);
      const VkDeviceSize mode_bytes = blender.modes().size();
      GpuBuffer copy_dst(ctx, mode_bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
      Timestamps ts(ctx);
      std::vector<float> alpha(big_modes, 0.5f);
      std::vector<double> blend_ms, copy_ms;
      for (int r = 0; r < reps + 2; ++r) {
        const double b = ts.measure([&](VkCommandBuffer cmd) { blender.record_blend(cmd, alpha); });
        const double c = ts.measure([&](VkCommandBuffer cmd) {
          VkBufferCopy region{0, 0, mode_bytes};
          vkCmdCopyBuffer(cmd, blender.modes().buffer(), copy_dst.buffer(), 1, &region);
        });
        if (r >= 2) blend_ms.push_back(b), copy_ms.push_back(c);  // first two: warm-up
      }
      // Bytes that must move: blend reads the modes and the mean and writes the positions; the copy reads
      // and writes the modes' bytes.
      const double blend_bytes = double(mode_bytes) + 2.0 * 12.0 * big_vertices;
      const double copy_bytes = 2.0 * double(mode_bytes);
      const double blend_gbs = blend_bytes / (median(blend_ms) * 1e-3) / 1e9;
      const double copy_gbs = copy_bytes / (median(copy_ms) * 1e-3) / 1e9;
      std::printf("\n| synthetic %d vertices x %d modes (%.0f MB of modes) | ms | GB/s |\n", big_vertices, big_modes,
                  double(mode_bytes) / 1e6);
      std::printf("|---|---:|---:|\n");
      std::printf("| blend (compute, per frame) | %.2f | %.2f |\n", median(blend_ms), blend_gbs);
      std::printf("| vkCmdCopyBuffer of the modes' bytes | %.2f | %.2f |\n", median(copy_ms), copy_gbs);
      std::printf("| blend bandwidth / copy bandwidth | | %.0f %% |\n", 100.0 * blend_gbs / copy_gbs);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_render: %s\n", e.what());
    return 1;
  }
  return 0;
}
