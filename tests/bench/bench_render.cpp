// bench_render: speed of the Vulkan engine (lavapipe here; any GPU the device picks elsewhere).
//   1. sample-like model (textured Lee Perry-Smith scan, 9.3k vertices, 7 random smooth modes) at 1280×720:
//      blend + normals + render per frame without readback (target ≥ 120 frames/s on lavapipe), with
//      readback, and with readback + EXR writing, frames in flight (the host writes frame i while the
//      device renders frame i + 1); configurations that bound the cost (colour only, no MSAA, a flat
//      fragment shader), the FXAA pass alone next to 4x MSAA, and a per-phase breakdown from timestamps.
//   2. synthetic 1 M vertices × 64 modes (a grid mesh): blend time per frame (GPU timestamps) and achieved
//      bandwidth, next to vkCmdCopyBuffer of the same bytes in the same run (target ≥ 50 % of the copy);
//      the normals (face normals + gather) timed separately.
// Medians over the frames / repetitions (frame rates: median interval between consecutive frames).
// Usage: bench_render [--frames N] [--reps R] [--vertices V] [--modes Q] [--no-big] [--no-sample] [--png OUT]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <random>
#include <string>
#include <vector>
#include <unistd.h>

#include "dense_blender.h"
#include "engine/fxaa_harness.h"
#include "formats/exr_io.h"
#include "formats/mesh_io.h"
#include "gpu_context.h"
#include "headless_renderer.h"
#include "srgb_image.h"
#include "vk_check.h"
#include "bench_support.h"

using namespace dh;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

using dh::bench::median;

std::vector<float> alpha_at(int frame, int q) {
  std::vector<float> a(q);
  for (int k = 0; k < q; ++k) a[k] = 1.5f * std::sin(0.13f * frame * (k + 1) + k);
  return a;
}

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Frames in flight: submit frame f + 1 before collecting frame f, so the host-side work on frame f
// (`consume`: conversion, EXR writing) overlaps the device's work on frame f + 1. Returns the median
// interval between consecutive collected frames (ms).
template <class Consume>
double pipelined_ms(HeadlessRenderer& r, int frames, int q, bool readback, Consume&& consume) {
  std::vector<double> intervals;
  int slot = r.submit(alpha_at(0, q), readback);
  auto last = Clock::now();
  for (int f = 0; f < frames; ++f) {
    const int next = f + 1 < frames ? r.submit(alpha_at(f + 1, q), readback) : -1;
    FrameImages img = r.collect(slot);
    consume(f, std::move(img));
    const auto now = Clock::now();
    if (f > 0) intervals.push_back(std::chrono::duration<double, std::milli>(now - last).count());
    last = now;
    slot = next;
  }
  r.wait_idle();
  return median(intervals);
}

ExrFrame exr_frame(FrameImages&& img, int f, int q) {
  ExrFrame e;
  e.width = img.width;
  e.height = img.height;
  e.rgba = std::move(img.rgba);
  e.depth = std::move(img.distance);
  e.normal = std::move(img.normal);
  e.frame_index = f;
  e.coefficients = alpha_at(f, q);
  return e;
}

// A grid of nx × ny vertices (mm) and its 2(nx-1)(ny-1) triangles: the big model's topology (normals).
void grid(int nx, int ny, std::vector<float>& positions, std::vector<std::int32_t>& triangles) {
  positions.resize(3 * size_t(nx) * ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      float* p = &positions[3 * (size_t(j) * nx + i)];
      p[0] = 0.2f * i, p[1] = 0.2f * j, p[2] = 5.0f * std::sin(0.01f * i) * std::cos(0.013f * j);
    }
  triangles.clear();
  triangles.reserve(6 * size_t(nx - 1) * (ny - 1));
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      triangles.insert(triangles.end(), {a, b, d, a, d, c});
    }
}

// Bounding rectangle of the pixels with coverage > 0, grown by `margin` pixels (within the frame).
VkRect2D covered_rect(const FrameImages& img, int margin) {
  int x0 = img.width, y0 = img.height, x1 = -1, y1 = -1;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (img.rgba[4 * (size_t(y) * img.width + x) + 3] > 0)
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
  if (x1 < 0) return {{0, 0}, {1, 1}};
  x0 = std::max(0, x0 - margin), y0 = std::max(0, y0 - margin);
  x1 = std::min(img.width - 1, x1 + margin), y1 = std::min(img.height - 1, y1 + margin);
  return {{x0, y0}, {uint32_t(x1 - x0 + 1), uint32_t(y1 - y0 + 1)}};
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
  int frames = 40, reps = 7, big_vertices = 1000000, big_modes = 64;
  bool big = true, sample = true;
  std::string png;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--frames") frames = std::max(3, std::atoi(next().c_str()));
    else if (a == "--reps") reps = std::max(1, std::atoi(next().c_str()));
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
    std::printf("bench_render: medians; GPU times from timestamps where the device has them\n");
    // ---- 1. sample-like model at 1280×720 ------------------------------------------------------------
    if (sample) {
      constexpr int q = 7;
      const DenseModel model = bench::sample_like_model(q);
      auto make = [&](int msaa, bool data, bool flat, bool profile, bool clip = true) {
        HeadlessOptions options;
        options.width = 1280;
        options.height = 720;
        options.msaa = msaa;
        options.data_channels = data;
        options.face.flat_fragment = flat;
        options.face.clip_to_bounds = clip;
        options.profile = profile;
        options.gpu.log = [](const std::string&) {};
        auto r = std::make_unique<HeadlessRenderer>(model, options);
        for (int f = 0; f < 3; ++f) r->render_without_readback(alpha_at(f, q));  // warm-up
        return r;
      };
      auto no_readback = [&](HeadlessRenderer& r) {
        return pipelined_ms(r, frames, q, false, [](int, FrameImages&&) {});
      };
      std::printf("\n| sample-like model (%d vertices, %d triangles, %d modes), 1280x720, %d frames | ms/frame | frames/s |\n",
                  model.vertex_count(), model.mean.triangle_count(), q, frames);
      std::printf("|---|---:|---:|\n");
      auto row = [](const char* what, double ms) { std::printf("| %s | %.2f | %.1f |\n", what, ms, 1000.0 / ms); };
      {
        auto r = make(4, true, false, false);
        std::printf("device: %s, %dx MSAA\n", r->context().device_description().c_str(), int(r->samples()));
        std::vector<double> sequential, record;
        for (int f = 0; f < frames; ++f) {
          const auto t0 = Clock::now();
          r->render_without_readback(alpha_at(f, q));
          sequential.push_back(ms_since(t0));
          record.push_back(r->last_record_ms());
        }
        row("EXR config (4x MSAA, colour + normal + distance): blend + normals + render, no readback, one frame at a time", median(sequential));
        row("... same, 2 frames in flight", no_readback(*r));
        std::printf("| (host time recording + submitting one frame: %.3f ms) | | |\n", median(record));
        const int exr_frames = std::max(6, frames / 3);
        row("... + readback, 2 frames in flight", pipelined_ms(*r, exr_frames, q, true, [](int, FrameImages&&) {}));
        const fs::path exr_dir = fs::temp_directory_path() / ("bench_render_" + std::to_string(::getpid()));
        fs::create_directories(exr_dir);
        auto write = [&](int f, FrameImages&& img) {
          char name[32];
          std::snprintf(name, sizeof name, "frame_%05d.exr", f);
          write_exr(exr_dir / name, exr_frame(std::move(img), f, q));
        };
        std::vector<double> exr_sequential, exr_only;
        for (int f = 0; f < exr_frames; ++f) {
          const auto t0 = Clock::now();
          FrameImages img = r->render(alpha_at(f, q));
          const auto t1 = Clock::now();
          write(f, std::move(img));
          exr_only.push_back(ms_since(t1));
          exr_sequential.push_back(ms_since(t0));
        }
        row("... + readback + EXR write (ZIP), one frame at a time", median(exr_sequential));
        std::printf("| (of which EXR conversion + ZIP + write: %.2f ms) | | |\n", median(exr_only));
        row("... + readback + EXR write, EXR of frame i written while frame i+1 renders", pipelined_ms(*r, exr_frames, q, true, write));
        // The EXR path as `densehead render` runs it (frame i written while frame i + 1 renders) for each
        // compression, with OpenEXR compressing on one thread (the old path) or on all cores, the
        // configurations interleaved twice (A B C … A B C …) so that the machine's drift hits all of them.
        struct ExrConfig {
          const char* name;
          ExrCompression compression;
          int threads;
          std::vector<double> ms;
          std::uintmax_t bytes = 0;
        };
        std::vector<ExrConfig> configs = {{"ZIP, 1 thread (before)", ExrCompression::Zip, 1, {}},
                                          {"ZIP, OpenEXR threads on all cores (default)", ExrCompression::Zip, 0, {}},
                                          {"PIZ, all cores", ExrCompression::Piz, 0, {}},
                                          {"DWAA, all cores", ExrCompression::Dwaa, 0, {}},
                                          {"none, all cores", ExrCompression::None, 0, {}}};
        for (int round = 0; round < 2; ++round)
          for (ExrConfig& c : configs) {
            set_exr_thread_count(c.threads);
            ExrWriteOptions options;
            options.compression = c.compression;
            c.ms.push_back(pipelined_ms(*r, exr_frames, q, true, [&](int f, FrameImages&& img) {
              char name[32];
              std::snprintf(name, sizeof name, "frame_%05d.exr", f);
              write_exr(exr_dir / name, exr_frame(std::move(img), f, q), options);
            }));
            c.bytes = fs::file_size(exr_dir / "frame_00000.exr");
          }
        set_exr_thread_count(1);
        const double before = median(configs[0].ms);
        for (const ExrConfig& c : configs) {
          char what[160];
          std::snprintf(what, sizeof what, "... EXR %s, 2 in flight: %.2fx the frames/s of the first, %.1f MB a frame",
                        c.name, before / median(c.ms), double(c.bytes) / 1e6);
          row(what, median(c.ms));
        }
        fs::remove_all(exr_dir);
      }
      {
        auto r = make(4, false, false, false);
        row("colour only (PNG / preview config), 4x MSAA, no readback, 2 in flight", no_readback(*r));
      }
      // The render area: the face's screen rectangle (default) against the whole target, same run.
      for (const bool data : {false, true}) {
        auto clipped = make(4, data, false, false, true);
        auto whole = make(4, data, false, false, false);
        const double c = no_readback(*clipped), w = no_readback(*whole);
        std::printf(
            "| %s, 4x MSAA: render area = whole target %.2f ms, = the face's screen rectangle %.2f ms "
            "(%.2fx) | %.2f | %.1f |\n",
            data ? "EXR config" : "colour only", w, c, w / c, c, 1000.0 / c);
      }
      {
        auto r = make(1, false, false, false);
        row("colour only, no MSAA, no readback, 2 in flight", no_readback(*r));
      }
      {
        auto r = make(1, false, true, false);
        row("colour only, no MSAA, flat fragment shader (raster + depth bound), 2 in flight", no_readback(*r));
      }
      {
        auto r = make(4, false, true, false);
        row("colour only, 4x MSAA, flat fragment shader (raster + per-sample depth/colour + resolve), 2 in "
            "flight",
            no_readback(*r));
      }
      {
        auto r = make(4, true, true, false);
        row("EXR config with a flat fragment shader (clears + raster + 3 MSAA resolves bound), 2 in flight", no_readback(*r));
      }
      // FXAA (engine/fxaa_pass.h) on the 1-sample colour frame of this model, the pass alone (timestamps),
      // next to what the 1-sample and the 4x MSAA colour-only frames cost in the same run.
      {
        auto one = make(1, false, false, false);
        auto four = make(4, false, false, false);
        const double one_ms = no_readback(*one), four_ms = no_readback(*four);
        const FrameImages img = one->render(alpha_at(0, q));
        test::FxaaHarness fxaa(one->context(), img.width, img.height);
        fxaa.upload(img.rgba);
        const VkRect2D face = covered_rect(img, 2);
        Timestamps ts(one->context());
        auto time_pass = [&](const VkRect2D& area) {
          std::vector<double> ms;
          for (int f = 0; f <= frames; ++f) {
            const double t = ts.measure([&](VkCommandBuffer cmd) { fxaa.record_pass(cmd, area); });
            if (f > 0) ms.push_back(t);  // the first: warm-up
          }
          return median(ms);
        };
        const double whole_ms = time_pass({{0, 0}, {uint32_t(img.width), uint32_t(img.height)}});
        const double face_ms = time_pass(face);
        row("FXAA pass alone, whole 1280x720 frame (RGBA16F -> RGBA16F, the 1-sample face frame)", whole_ms);
        char what[160];
        std::snprintf(what, sizeof what, "FXAA pass alone, area = the face's rectangle + 2 px (%ux%u)", face.extent.width,
                      face.extent.height);
        row(what, face_ms);
        std::printf("| colour only: 1 sample %.2f ms + FXAA (face area) %.2f ms = %.2f ms vs 4x MSAA %.2f ms (same run) | %.2f | %.1f |\n",
                    one_ms, face_ms, one_ms + face_ms, four_ms, one_ms + face_ms, 1000.0 / (one_ms + face_ms));
      }
      // Per phase, from timestamps (lavapipe flushes at each timestamp: frames do not overlap here).
      for (const bool data : {true, false}) {
        auto r = make(4, data, false, true);
        std::vector<double> blend, normals, render, render_rb;
        for (int f = 0; f < frames; ++f) {
          for (const bool rb : {false, true}) {
            const int slot = r->submit(alpha_at(f, q), rb);
            r->collect(slot);
            const FrameProfile p = r->profile(slot);
            if (!rb) blend.push_back(p.blend_ms), normals.push_back(p.normals_ms), render.push_back(p.render_ms);
            else render_rb.push_back(p.render_ms);
          }
        }
        std::printf("| phases, %s, 4x MSAA: blend %.2f ms, normals %.2f ms, face pass + resolve %.2f ms, readback copies %.2f ms | | |\n",
                    data ? "EXR config" : "colour only", median(blend), median(normals), median(render),
                    median(render_rb) - median(render));
      }
      if (!png.empty()) {
        auto r = make(4, false, false, false);
        write_png(png, srgb8_image(r->render(std::vector<float>(q, 0.0f)), false, 0.02f));
      }
    }

    // ---- 2. synthetic 1 M × 64 blend vs a plain copy -------------------------------------------------
    if (big) {
      GpuContextOptions gpu;
      gpu.log = [](const std::string&) {};
      GpuContext ctx(gpu);
      const int nx = std::max(2, int(std::lround(std::sqrt(double(big_vertices)))));
      const int ny = std::max(2, big_vertices / nx);
      std::vector<float> mean;
      std::vector<std::int32_t> triangles;
      grid(nx, ny, mean, triangles);
      BlendGeometry g;
      g.vertex_count = nx * ny;
      g.mode_count = big_modes;
      g.mean = mean;  // modes: filled on the GPU (no 768 MB host upload)
      g.triangles = triangles;
      DenseBlender blender(ctx, g);
      const VkDeviceSize mode_bytes = blender.modes().size();
      GpuBuffer copy_dst(ctx, mode_bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
      Timestamps ts(ctx);
      std::vector<float> alpha(big_modes, 0.5f);
      std::vector<double> blend_ms, copy_ms, normals_ms;
      for (int r = 0; r < reps + 1; ++r) {
        const double b = ts.measure([&](VkCommandBuffer cmd) { blender.record_blend(cmd, alpha); });
        const double c = ts.measure([&](VkCommandBuffer cmd) {
          VkBufferCopy region{0, 0, mode_bytes};
          vkCmdCopyBuffer(cmd, blender.modes().buffer(), copy_dst.buffer(), 1, &region);
        });
        const double n = ts.measure([&](VkCommandBuffer cmd) { blender.record_normals(cmd); });
        if (r >= 1) blend_ms.push_back(b), copy_ms.push_back(c), normals_ms.push_back(n);  // first: warm-up
      }
      // Check the blend did its job (modes are the constant synthetic_mode_value).
      const std::vector<float> x = blender.read_positions();
      const float expect = mean[3] + 0.5f * big_modes * g.synthetic_mode_value;
      if (std::abs(x[3] - expect) > 1e-3f * (1 + std::abs(expect)))
        throw std::runtime_error("blend result wrong: " + std::to_string(x[3]) + " != " + std::to_string(expect));
      // Bytes that must move: blend reads the modes and the mean and writes the positions; the copy reads
      // and writes the modes' bytes.
      const double blend_bytes = double(mode_bytes) + 2.0 * 16.0 * double(blender.vec4_count());
      const double copy_bytes = 2.0 * double(mode_bytes);
      const double blend_gbs = blend_bytes / (median(blend_ms) * 1e-3) / 1e9;
      const double copy_gbs = copy_bytes / (median(copy_ms) * 1e-3) / 1e9;
      std::printf("\n| synthetic %d vertices x %d modes (%.0f MB of modes), %d reps | ms | GB/s |\n", g.vertex_count,
                  big_modes, double(mode_bytes) / 1e6, reps);
      std::printf("|---|---:|---:|\n");
      std::printf("| blend (compute, per frame) | %.2f | %.2f |\n", median(blend_ms), blend_gbs);
      std::printf("| vkCmdCopyBuffer of the modes' bytes (read + write counted) | %.2f | %.2f |\n", median(copy_ms), copy_gbs);
      std::printf("| blend bandwidth / copy bandwidth | | %.0f %% |\n", 100.0 * blend_gbs / copy_gbs);
      std::printf("| normals (%zu triangles: face normals + gather), not in the blend time | %.2f | |\n",
                  triangles.size() / 3, median(normals_ms));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_render: %s\n", e.what());
    return 1;
  }
  return 0;
}
