// Marker file speed at the paper's capture size: 39 000 frames × 209 markers (~6 % missing), C3D float,
// C3D int16 and TRC, write then read, best of 3. Prints one line per format, wall and CPU time (on a shared
// machine the wall time is mostly waiting for the disk); writes to a temporary folder (argv[3] or $TMPDIR).
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>

#include "formats/marker_io.h"

namespace {

struct Timing {
  double wall = 1e30, cpu = 1e30;  // seconds, best of 3; cpu = this process's user + system time
};

Timing best_of_3(const std::function<void()>& f) {
  Timing best;
  for (int k = 0; k < 3; ++k) {
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpu_start = std::clock();
    f();
    best.cpu = std::min(best.cpu, static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    best.wall = std::min(best.wall, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::stoi(argv[1]) : 39000;
  const int markers = argc > 2 ? std::stoi(argv[2]) : 209;
  std::vector<std::string> labels;
  for (int m = 0; m < markers; ++m) labels.push_back(std::string("M").append(std::to_string(m)));
  dh::MarkerSequence s = dh::MarkerSequence::with_size(frames, labels, 120.0);
  for (int t = 0; t < frames; ++t)
    for (int m = 0; m < markers; ++m) {
      if ((t / 50 + m) % 17 == 0) continue;
      s.observed(t, m) = 1;
      for (int c = 0; c < 3; ++c) s.positions(t, 3 * m + c) = 100.0f * std::sin(0.001f * t + m + c);
    }
  const std::filesystem::path dir =
      (argc > 3 ? std::filesystem::path(argv[3]) : std::filesystem::temp_directory_path()) / "densehead_bench_marker_io";
  std::filesystem::create_directories(dir);
  std::printf("marker I/O, %d frames x %d markers (best of 3)\n", frames, markers);
  struct Case {
    const char* name;
    std::filesystem::path path;
    std::function<void()> write, read;
  };
  const std::filesystem::path c3d = dir / "bench.c3d", c3d16 = dir / "bench16.c3d", trc = dir / "bench.trc";
  const Case cases[] = {
      {"C3D float", c3d, [&] { dh::write_c3d(c3d, s); }, [&] { dh::read_c3d(c3d); }},
      {"C3D int16", c3d16, [&] { dh::write_c3d(c3d16, s, {dh::C3dStorage::ScaledInt16, 0.01f}); },
       [&] { dh::read_c3d(c3d16); }},
      {"TRC", trc, [&] { dh::write_trc(trc, s); }, [&] { dh::read_trc(trc); }},
  };
  for (const Case& c : cases) {
    const Timing w = best_of_3(c.write);
    const Timing r = best_of_3(c.read);
    std::printf("  %-9s  %7.1f MB  write %.3f s (cpu %.3f s)  read %.3f s (cpu %.3f s)\n", c.name,
                static_cast<double>(std::filesystem::file_size(c.path)) / 1e6, w.wall, w.cpu, r.wall, r.cpu);
  }
  std::filesystem::remove_all(dir);
  return 0;
}
