// Benchmark of the whole sparse stage (head alignment + pose smoothing + PCA with missing data + canonical
// modes) at paper scale: N = 209 markers, q = 7, the paper's occlusion statistics
// (tests/sparse/synthetic_capture.h), for T = 10 000, 39 000 (the paper's corpus) and 156 000 frames.
// Prints per-phase medians over the runs, time per frame (linear growth in T), the peak-memory increase
// (ru_maxrss) relative to the marker data, and — measured in the same runs, interleaved — two baselines
// that say how loaded the machine is: one plain read of the marker data and one copy of it into a fresh
// buffer (what any stage that aligns the data must do at least once). On a machine shared with compilers,
// compare the ratio to the baseline rather than the seconds alone; the CPU time (user + system, both
// threads) is what the stage costs whatever the load: on two idle cores the wall time is about half of it.
//   build-sparse/tests/bench/bench_sparse [runs=5] [T ...]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "sparse/sparse_modes.h"
#include "sparse/synthetic_capture.h"

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
long max_rss_kb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}
}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  std::vector<int> sizes;
  for (int a = 2; a < argc; ++a) sizes.push_back(std::atoi(argv[a]));
  if (sizes.empty()) sizes = {10000, 39000, 156000};
  std::printf("sparse stage benchmark: N = 209, q = 7, paper occlusion, %d runs each (median)\n", runs);
  for (int frames : sizes) {
    dh::test::SyntheticCaptureOptions o;
    o.frames = frames;
    o.seed = 7;
    const dh::test::SyntheticCapture s = dh::test::make_synthetic_capture(o);
    const double data_mb = (s.markers.positions.size() * 4.0 + s.markers.observed.size()) / 1e6;
    std::vector<double> total, cpu, head, align, setup, rpca, ls_init, em, canonical, read_base, copy_base;
    long rss_before = max_rss_kb(), rss_after = 0;
    int iterations = 0, patterns = 0, passes = 0, window = 0;
    volatile double sink = 0;
    for (int run = 0; run < runs; ++run) {
      {
        // Baselines: one read of every float, and one copy into a fresh buffer.
        auto start = Clock::now();
        const float* p = s.markers.positions.data();
        const long n = s.markers.positions.size();
        double acc0 = 0, acc1 = 0, acc2 = 0, acc3 = 0;
        for (long i = 0; i + 4 <= n; i += 4) {
          acc0 += p[i];
          acc1 += p[i + 1];
          acc2 += p[i + 2];
          acc3 += p[i + 3];
        }
        sink = sink + acc0 + acc1 + acc2 + acc3;
        read_base.push_back(seconds_since(start));
        start = Clock::now();
        std::unique_ptr<float[]> copy(new float[n]);
        std::memcpy(copy.get(), p, sizeof(float) * n);
        sink = sink + copy[n / 2];
        copy_base.push_back(seconds_since(start));
      }
      dh::SparseModesOptions options;
      const double cpu_start = cpu_seconds();
      const auto start = Clock::now();
      const dh::SparseModesResult r = dh::compute_sparse_modes(s.markers, options);
      total.push_back(seconds_since(start));
      cpu.push_back(cpu_seconds() - cpu_start);
      head.push_back(r.timings.head_s);
      align.push_back(r.timings.align_s);
      setup.push_back(r.pca.timings.setup_s);
      rpca.push_back(r.pca.timings.reduced_pca_s);
      ls_init.push_back(r.pca.timings.init_s - r.pca.timings.reduced_pca_s);
      em.push_back(r.pca.timings.em_s);
      canonical.push_back(r.pca.timings.canonical_s);
      iterations = r.pca.iterations;
      patterns = r.pca.patterns;
      passes = r.pca.timings.init_passes;
      window = r.head.pose_smoothing;
      rss_after = max_rss_kb();
    }
    const double peak_mb = (rss_after - rss_before) * 1024.0 / 1e6;
    std::printf("T = %6d: total %.3f s wall, %.3f s CPU (%.2f us/frame; %.1fx one data read, %.1fx one fresh copy) | "
                "alignment %.3f (head fit + smoothing ±%d), aligned copy %.3f, pca setup %.3f, R-PCA %.3f (%d passes), "
                "LS init %.3f, EM %.3f (%d it), canonical %.4f | %d patterns | baselines: read %.4f s, copy %.4f s | "
                "data %.0f MB, peak RSS increase %.0f MB (%.2fx data)\n",
                frames, median(total), median(cpu), 1e6 * median(total) / frames, median(total) / median(read_base),
                median(total) / median(copy_base), median(head), window, median(align), median(setup), median(rpca),
                passes, median(ls_init), median(em), iterations, median(canonical), patterns, median(read_base),
                median(copy_base), data_mb, peak_mb, peak_mb / data_mb);
    std::fflush(stdout);
  }
  return 0;
}
