// bench_play: frames per second of `densehead play` in a window (a private Xvfb, the swapchain on whatever
// device the engine picks: lavapipe here), 1280×720, vsync off, for the sample model and a 1 M-vertex model,
// with each anti-aliasing mode; beside them, in the same run, the headless path (HeadlessRenderer, colour
// only, no readback) on the same models. Medians of frame intervals.
//
// Usage: bench_play [--model model.glb] [--frames N] [--no-big]
//   --model: the sample model `densehead demo` builds (out/demo/model.glb); default: the textured Lee
//   Perry-Smith scan with 7 smooth modes (as bench_render).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>

#include "common/run_command.h"
#include "formats/dense_model_io.h"
#include "formats/mesh_io.h"
#include "headless_renderer.h"
#include "player/xvfb_display.h"
#include "bench_support.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

using dh::bench::median;

// An n × n grid "face" (a dome, 200 mm across) with q modes of smooth waves: (n + 1)² vertices.
dh::DenseModel grid_model(int n, int q) {
  dh::DenseModel m;
  const int V = (n + 1) * (n + 1);
  m.mean.positions.resize(V, 3);
  m.position_modes.resize(3 * V, q);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const int v = j * (n + 1) + i;
      const float x = -100.0f + 200.0f * i / n, y = -100.0f + 200.0f * j / n;
      m.mean.positions.row(v) << x, y, 60.0f * std::sqrt(std::max(0.0f, 1.0f - (x * x + y * y) / 2e4f));
      for (int k = 0; k < q; ++k)
        for (int c = 0; c < 3; ++c) m.position_modes(3 * v + c, k) = 2.0f * std::sin(0.03f * (k + 1) * (x + 2 * y) + c);
    }
  m.mean.triangles.resize(2 * n * n, 3);
  int f = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.mean.triangles.row(f++) << a, b, d;
      m.mean.triangles.row(f++) << a, d, c;
    }
  for (int k = 0; k < q; ++k) m.mode_names.push_back("mode" + std::to_string(k + 1));
  m.sigma = Eigen::VectorXd::Ones(q);
  m.explained_variance = Eigen::VectorXd::Constant(q, 1.0 / q);
  return m;
}

// Median frame interval (ms) of the window player: frames drawn after a warm-up, from its `report` lines.
struct WindowFigure {
  double frame_ms = 0, fps = 0;
  std::string antialiasing;
};

WindowFigure window_fps(const fs::path& model, const std::string& aa, int frames, const fs::path& dir) {
  // Reports every 30 frames after a warm-up; the player's frame_ms is the median over its last second.
  std::string script = "set mode1 1.0\nwait 20\n";
  std::vector<double> medians;
  for (int i = 0; i < std::max(1, frames / 30); ++i) script += "wait 30\nreport\n";
  script += "quit\n";
  std::ofstream(dir / "bench.script") << script;
  const dh::test::XvfbDisplay x("1920x1080x24");
  const auto run = dh::test::run_command(x.environment() + DENSEHEAD_BINARY + " play --vsync off --width 1280 --height 720 --aa " +
                                         aa + " --model " + model.string() + " --script " + (dir / "bench.script").string());
  if (run.exit_code != 0) throw std::runtime_error("densehead play failed:\n" + run.output);
  std::istringstream in(run.output);
  WindowFigure out;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("report ", 0) != 0) continue;
    const auto pos = line.find("frame_ms=");
    medians.push_back(std::stod(line.substr(pos + 9)));
  }
  const auto pos = run.output.find("anti-aliasing ");
  if (pos != std::string::npos) out.antialiasing = run.output.substr(pos + 14, run.output.find(',', pos) - pos - 14);
  out.frame_ms = median(medians);
  out.fps = out.frame_ms > 0 ? 1000.0 / out.frame_ms : 0;
  return out;
}

// Headless: blend + normals + face pass, colour only, no readback, two frames in flight; median interval.
double headless_ms(const dh::DenseModel& model, int msaa, int frames) {
  dh::HeadlessOptions options;
  options.msaa = msaa;
  options.data_channels = false;
  options.gpu.log = [](const std::string&) {};
  dh::HeadlessRenderer r(model, options);
  const int q = model.mode_count();
  auto alpha = [q](int f) {
    std::vector<float> a(static_cast<size_t>(q));
    for (int k = 0; k < q; ++k) a[size_t(k)] = 1.5f * std::sin(0.13f * f * (k + 1) + k);
    return a;
  };
  std::vector<double> intervals;
  for (int f = 0; f < 5; ++f) r.render_without_readback(alpha(f));  // warm-up
  std::vector<float> first = alpha(0);
  int slot = r.submit(first, false);
  auto last = Clock::now();
  for (int f = 0; f < frames; ++f) {
    const std::vector<float> a = alpha(f + 1);
    const int next = r.submit(a, false);
    r.collect(slot);
    const auto now = Clock::now();
    intervals.push_back(std::chrono::duration<double, std::milli>(now - last).count());
    last = now;
    slot = next;
  }
  r.collect(slot);
  return median(intervals);
}

void bench_model(const std::string& name, const dh::DenseModel& model, const fs::path& glb, int frames) {
  std::printf("\n| %s (%d vertices, %d modes), 1280x720 | median ms/frame | frames/s |\n|---|---|---|\n", name.c_str(),
              model.vertex_count(), model.mode_count());
  const fs::path dir = glb.parent_path();
  for (const std::string aa : {"fxaa", "msaa", "none"}) {
    const WindowFigure w = window_fps(glb, aa, frames, dir);
    std::printf("| window (`play --vsync off --aa %s`: %s), UI on | %.2f | %.1f |\n", aa.c_str(), w.antialiasing.c_str(),
                w.frame_ms, w.fps);
    std::fflush(stdout);
  }
  for (int msaa : {1, 4}) {
    const double ms = headless_ms(model, msaa, frames);
    std::printf("| headless, same run (HeadlessRenderer, colour only, no readback, %dx MSAA) | %.2f | %.1f |\n", msaa, ms,
                1000.0 / ms);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  fs::path model_path;
  int frames = 150;
  bool big = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--model" && i + 1 < argc) model_path = argv[++i];
    else if (a == "--frames" && i + 1 < argc) frames = std::max(30, std::atoi(argv[++i]));
    else if (a == "--no-big") big = false;
    else {
      std::fprintf(stderr, "usage: bench_play [--model model.glb] [--frames N] [--no-big]\n");
      return 2;
    }
  }
  try {
    const fs::path dir = fs::temp_directory_path() / ("bench_play-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    if (model_path.empty()) {
      const dh::DenseModel sample = dh::bench::sample_like_model(7);
      dh::write_dense_model_glb(dir / "sample.glb", sample);
      bench_model("sample-like model (Lee Perry-Smith scan)", sample, dir / "sample.glb", frames);
    } else {
      const dh::DenseModel sample = dh::read_dense_model_glb(model_path);
      fs::copy_file(model_path, dir / "sample.glb", fs::copy_options::overwrite_existing);
      bench_model(model_path.filename().string(), sample, dir / "sample.glb", frames);
    }
    if (big) {
      const dh::DenseModel grid = grid_model(999, 7);  // 1 000 000 vertices
      dh::write_dense_model_glb(dir / "big.glb", grid);
      bench_model("1 M-vertex grid", grid, dir / "big.glb", std::max(30, frames / 3));
    }
    fs::remove_all(dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_play: %s\n", e.what());
    return 1;
  }
  return 0;
}
