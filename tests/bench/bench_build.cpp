// Benchmark of `densehead build` end to end (the real program, DENSEHEAD_BINARY) at paper scale: the sample
// synthesizer's capture extended to T = 39 000 frames at 120 Hz (209 markers, the paper's occlusion), its
// 15 viseme scans (~10–15 k vertices each, 1024² textures), q = 7. Then the same with every scan subdivided
// to ~100 k vertices. Prints the median over the runs of the end-to-end wall time and of each stage that
// `build` reports (report.json "timings_s": read inputs, sparse modes, sparse triangulation, scan fits,
// transfer, densify, leave-one-out, model, write model, end to end). Target (issue 4): <= 3 s at paper
// scale on the 2-core machine. The machine is shared: read the medians, not single runs.
//   cmake -S . -B build-bench -G Ninja -DCMAKE_BUILD_TYPE=Release -DDENSEHEAD_BENCHMARKS=ON
//   cmake --build build-bench --target bench_build densehead && build-bench/tests/bench/bench_build [runs=5] [build flags…]
// (the build flags are appended to every `densehead build`, e.g. --no-marker-dots).
// Inputs are written once to $TMPDIR/densehead_bench_build (kept, reused when present: delete to redo).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/run_command.h"
#include "formats/marker_io.h"
#include "formats/mesh_io.h"
#include "synth/sample_dataset.h"

namespace fs = std::filesystem;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Loop subdivision without smoothing: every triangle split 1 → 4 at its edge midpoints (shared midpoints),
// UVs interpolated; the surface is unchanged, the vertex count grows ~4×.
dh::Mesh subdivide(const dh::Mesh& m) {
  dh::Mesh out;
  const Eigen::Index V = m.positions.rows();
  std::map<std::pair<int, int>, int> mid;
  std::vector<Eigen::RowVector3f> pos;
  std::vector<Eigen::RowVector2f> uv;
  const bool has_uv = m.uvs.rows() == V;
  for (Eigen::Index v = 0; v < V; ++v) {
    pos.push_back(m.positions.row(v));
    if (has_uv) uv.push_back(m.uvs.row(v));
  }
  auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    const int id = static_cast<int>(pos.size());
    pos.push_back(0.5f * (m.positions.row(a) + m.positions.row(b)));
    if (has_uv) uv.push_back(0.5f * (m.uvs.row(a) + m.uvs.row(b)));
    mid.emplace(key, id);
    return id;
  };
  out.triangles.resize(4 * m.triangles.rows(), 3);
  for (Eigen::Index f = 0; f < m.triangles.rows(); ++f) {
    const int a = m.triangles(f, 0), b = m.triangles(f, 1), c = m.triangles(f, 2);
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    out.triangles.row(4 * f) << a, ab, ca;
    out.triangles.row(4 * f + 1) << ab, b, bc;
    out.triangles.row(4 * f + 2) << ca, bc, c;
    out.triangles.row(4 * f + 3) << ab, bc, ca;
  }
  out.positions.resize(static_cast<Eigen::Index>(pos.size()), 3);
  for (size_t i = 0; i < pos.size(); ++i) out.positions.row(static_cast<Eigen::Index>(i)) = pos[i];
  if (has_uv) {
    out.uvs.resize(static_cast<Eigen::Index>(uv.size()), 2);
    for (size_t i = 0; i < uv.size(); ++i) out.uvs.row(static_cast<Eigen::Index>(i)) = uv[i];
  }
  out.texture = m.texture;
  out.texture_name = m.texture_name;
  return out;
}

// ~`target` vertices: one 1 → 4 subdivision, then evenly spread triangles split 1 → 3 at their centroid
// (each adds one vertex) for the rest. The surface is unchanged.
dh::Mesh refine_to(const dh::Mesh& m, int target) {
  dh::Mesh s = subdivide(m);
  const Eigen::Index V = s.positions.rows(), F = s.triangles.rows();
  const Eigen::Index extra = std::clamp<Eigen::Index>(target - V, 0, F);
  if (extra == 0) return s;
  const bool has_uv = s.uvs.rows() == V;
  s.positions.conservativeResize(V + extra, 3);
  if (has_uv) s.uvs.conservativeResize(V + extra, 2);
  s.triangles.conservativeResize(F + 2 * extra, 3);
  for (Eigen::Index k = 0; k < extra; ++k) {
    const Eigen::Index f = k * F / extra, c = V + k;
    const Eigen::RowVector3i t = s.triangles.row(f);
    s.positions.row(c) = (s.positions.row(t(0)) + s.positions.row(t(1)) + s.positions.row(t(2))) / 3.0f;
    if (has_uv) s.uvs.row(c) = (s.uvs.row(t(0)) + s.uvs.row(t(1)) + s.uvs.row(t(2))) / 3.0f;
    s.triangles.row(f) << t(0), t(1), static_cast<int>(c);
    s.triangles.row(F + 2 * k) << t(1), t(2), static_cast<int>(c);
    s.triangles.row(F + 2 * k + 1) << t(2), t(0), static_cast<int>(c);
  }
  return s;
}

struct Inputs {
  fs::path markers, scans13k, scans100k;
  int frames = 0, markers_count = 0;
  double vertices13k = 0, vertices100k = 0;
};

Inputs make_inputs(const fs::path& dir) {
  Inputs in;
  in.markers = dir / "markers.c3d";
  in.scans13k = dir / "scans13k";
  in.scans100k = dir / "scans100k";
  // Inputs written before the scans carried their textures are written again.
  if (!fs::exists(dir / "done") || !fs::exists(in.scans13k / "a.png")) {
    std::printf("writing the inputs to %s (once) ...\n", dir.string().c_str());
    std::fflush(stdout);
    fs::remove_all(dir);
    fs::create_directories(in.scans13k);
    fs::create_directories(in.scans100k);
    dh::SynthOptions o;
    o.assets_dir = dh::default_assets_dir(fs::path(DENSEHEAD_SOURCE_DIR) / "assets");
    o.frames = 39000;
    o.threads = 2;
    const dh::SampleDataset d = dh::synthesize_sample(o);
    dh::write_c3d(in.markers, d.markers);
    for (const auto& s : d.scans) {
      dh::Mesh m = s.mesh;
      m.texture = d.texture.image;  // the painted dots: the build's marker-dot stage finds them
      m.texture_name = s.label;
      dh::write_ply(in.scans13k / (s.label + ".ply"), m);
      dh::write_ply(in.scans100k / (s.label + ".ply"), refine_to(m, 100000));
    }
    std::ofstream(dir / "done") << "ok\n";
  }
  return in;
}

struct Timings {
  std::map<std::string, std::vector<double>> stage;
  std::vector<double> wall;
};

void run(const std::string& name, const Inputs& in, const fs::path& scans, const fs::path& out, int runs,
         const std::string& extra_flags) {
  Timings t;
  int vertices = 0;
  for (int r = 0; r < runs; ++r) {
    const std::string cmd = std::string(DENSEHEAD_BINARY) + " build -q --markers " + in.markers.string() +
                            " --scans " + scans.string() + " --out " + (out / "model.glb").string() +
                            " --report " + (out / "report.json").string() + extra_flags;
    const auto start = std::chrono::steady_clock::now();
    const dh::test::CommandResult res = dh::test::run_command(cmd);
    t.wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    if (res.exit_code != 0) {
      std::printf("%s: build failed (exit %d):\n%s\n", name.c_str(), res.exit_code, res.output.c_str());
      std::exit(1);
    }
    std::ifstream f(out / "report.json");
    const nlohmann::json j = nlohmann::json::parse(f);
    for (const auto& [stage, seconds] : j["timings_s"].items()) t.stage[stage].push_back(seconds.get<double>());
    if (j.contains("dense") && j["dense"].contains("vertices")) vertices = j["dense"]["vertices"].get<int>();
  }
  std::printf("%s (%d model vertices), %d runs, medians: process wall %.3f s\n", name.c_str(), vertices, runs,
              median(t.wall));
  for (const char* stage :
       {"read inputs", "sparse modes", "sparse triangulation", "scan fits", "marker dots", "transfer",
        "texture slide", "densify", "second pass", "leave-one-out", "model", "write model", "end to end"})
    if (t.stage.count(stage)) std::printf("  %-22s %8.3f s\n", stage, median(t.stage[stage]));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  std::string extra_flags;  // e.g. --no-marker-dots, to compare a stage on and off side by side
  for (int i = 2; i < argc; ++i) extra_flags += std::string(" ") + argv[i];
  const char* tmp = std::getenv("TMPDIR");
  const fs::path dir = fs::path(tmp ? tmp : "/tmp") / "densehead_bench_build";
  const Inputs in = make_inputs(dir);
  fs::create_directories(dir / "out");
  run("paper scale: T = 39000, 15 scans ~13 k vertices", in, in.scans13k, dir / "out", runs, extra_flags);
  run("T = 39000, 15 scans ~100 k vertices", in, in.scans100k, dir / "out", std::max(1, runs / 2), extra_flags);
  return 0;
}
