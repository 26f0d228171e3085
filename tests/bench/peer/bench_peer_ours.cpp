// bench_peer_ours: our side of the three.js peer benchmark (tests/bench/peer/run_peer.mjs drives it).
//   --export DIR        writes DIR/model.glb (the sample-like model bench_render uses: the textured Lee
//                       Perry-Smith scan, 7 smooth modes; mode k = morph target k, weights = α) and
//                       DIR/camera.json (our camera at 1280×720: view and OpenGL-convention projection,
//                       column-major), so that three.js renders the same face, framed the same way.
//   --round N [--msaa S] renders N frames colour only, 1280×720, S× MSAA (default 4), with the weights of frame f
//                       α_k = 1.5 sin(0.13 f (k+1) + k), two frames in flight, without and then with
//                       readback, and with a flat fragment shader (the bound: no shading at all); prints one
//                       JSON line: ms per frame (median interval), the face's pixel coverage (share of
//                       pixels with alpha > 0 in a read-back frame), the device.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "bench_support.h"
#include "common/error.h"
#include "formats/dense_model_io.h"
#include "headless_renderer.h"

using namespace dh;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kModes = 7, kWidth = 1280, kHeight = 720;

std::vector<float> alpha_at(int frame) {
  std::vector<float> a(kModes);
  for (int k = 0; k < kModes; ++k) a[k] = 1.5f * std::sin(0.13f * frame * (k + 1) + k);
  return a;
}

HeadlessOptions options(int msaa, bool flat = false) {
  HeadlessOptions o;
  o.width = kWidth, o.height = kHeight, o.msaa = msaa;
  o.face.flat_fragment = flat;
  o.data_channels = false;
  o.gpu.log = [](const std::string&) {};
  return o;
}

void write_matrix(std::ofstream& out, const char* name, const glm::mat4& m) {
  out << "  \"" << name << "\": [";
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) out << m[c][r] << (c == 3 && r == 3 ? "" : ", ");
  out << "]";
}

void export_peer_inputs(const fs::path& dir) {
  const DenseModel model = bench::sample_like_model(kModes);
  fs::create_directories(dir);
  write_dense_model_glb(dir / "model.glb", model);
  HeadlessRenderer r(model, options(4));
  // Vulkan clip (y down, depth 0..1) to OpenGL's (y up, depth −1..1): y' = −y, z' = 2z − w.
  glm::mat4 to_gl(1.0f);
  to_gl[1][1] = -1.0f, to_gl[2][2] = 2.0f, to_gl[3][2] = -1.0f;
  std::ofstream out(dir / "camera.json");
  out << "{\n  \"width\": " << kWidth << ", \"height\": " << kHeight << ",\n";
  write_matrix(out, "view", r.camera().view);
  out << ",\n";
  write_matrix(out, "projection_gl", to_gl * r.camera().proj);
  out << "\n}\n";
  if (!out) throw Error(dir.string() + "/camera.json: could not be written");
}

double pipelined_ms(HeadlessRenderer& r, int frames, bool readback) {
  std::vector<double> intervals;
  int slot = r.submit(alpha_at(0), readback);
  auto last = Clock::now();
  for (int f = 0; f < frames; ++f) {
    const int next = f + 1 < frames ? r.submit(alpha_at(f + 1), readback) : -1;
    r.collect(slot);
    const auto now = Clock::now();
    if (f > 0) intervals.push_back(std::chrono::duration<double, std::milli>(now - last).count());
    last = now;
    slot = next;
  }
  r.wait_idle();
  return bench::median(intervals);
}

void round(int frames, int msaa) {
  const DenseModel model = bench::sample_like_model(kModes);
  auto warm = [&](bool flat) {
    auto r = std::make_unique<HeadlessRenderer>(model, options(msaa, flat));
    for (int f = 0; f < 3; ++f) r->render_without_readback(alpha_at(f));  // warm-up
    return r;
  };
  const auto r = warm(false);
  const double plain = pipelined_ms(*r, frames, false);
  const double with_readback = pipelined_ms(*r, frames, true);
  const FrameImages img = r->render(alpha_at(0));
  long covered = 0;
  for (size_t i = 3; i < img.rgba.size(); i += 4) covered += img.rgba[i] > 0.0f;
  // The bound: the same frames with a flat fragment shader (no texture, no lighting): what rasterising,
  // the per-sample depth test and colour store and the resolve cost before any shading.
  const double flat = pipelined_ms(*warm(true), frames, false);
  std::printf("{\"ms\": %.3f, \"ms_readback\": %.3f, \"ms_flat\": %.3f, \"coverage\": %.4f, \"device\": \"%s\"}\n", plain,
              with_readback, flat, double(covered) / (double(img.width) * img.height),
              r->context().device_description().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc >= 3 ? argv[1] : "";
    if (mode == "--export" && argc == 3) {
      export_peer_inputs(argv[2]);
    } else if (mode == "--round" && (argc == 3 || (argc == 5 && std::string(argv[3]) == "--msaa"))) {
      round(std::max(3, std::atoi(argv[2])), argc == 5 ? std::atoi(argv[4]) : 4);
    } else {
      std::fprintf(stderr, "usage: bench_peer_ours --export DIR | --round FRAMES [--msaa 1|4]\n");
      return 2;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_peer_ours: %s\n", e.what());
    return 1;
  }
  return 0;
}
