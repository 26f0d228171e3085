// Benchmark of the whole sparse stage (head alignment + PCA with missing data + canonical modes) at paper
// scale: N = 209 markers, q = 7, the paper's occlusion statistics (tests/sparse/synthetic_capture.h), for
// T = 10 000, 39 000 (the paper's corpus) and 156 000 frames. Prints per-stage medians over the runs, time
// per frame (linear growth in T) and the peak-memory increase (ru_maxrss) relative to the marker data.
//   build-sparse/tests/bench/bench_sparse [runs=5]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "sparse/sparse_modes.h"
#include "sparse/synthetic_capture.h"

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
long max_rss_kb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}
}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  std::printf("sparse stage benchmark: N = 209, q = 7, paper occlusion, %d runs each (median)\n", runs);
  for (int frames : {10000, 39000, 156000}) {
    dh::test::SyntheticCaptureOptions o;
    o.frames = frames;
    o.seed = 7;
    const dh::test::SyntheticCapture s = dh::test::make_synthetic_capture(o);
    const double data_mb = (s.markers.positions.size() * 4.0 + s.markers.observed.size()) / 1e6;
    std::vector<double> total, head, align, setup, init, em, canonical;
    long rss_before = max_rss_kb(), rss_after = 0;
    int iterations = 0, patterns = 0;
    for (int run = 0; run < runs; ++run) {
      dh::SparseModesOptions options;
      const auto start = std::chrono::steady_clock::now();
      const dh::SparseModesResult r = dh::compute_sparse_modes(s.markers, options);
      total.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      head.push_back(r.timings.head_s);
      align.push_back(r.timings.align_s);
      setup.push_back(r.pca.timings.setup_s);
      init.push_back(r.pca.timings.init_s);
      em.push_back(r.pca.timings.em_s);
      canonical.push_back(r.pca.timings.canonical_s);
      iterations = r.pca.iterations;
      patterns = r.pca.patterns;
      rss_after = max_rss_kb();
    }
    const double peak_mb = (rss_after - rss_before) * 1024.0 / 1e6;
    std::printf("T = %6d: total %.3f s (%.2f us/frame) | head fit %.3f, align copy %.3f, pca setup %.3f, "
                "step 1-3 %.3f, EM %.3f (%d it), canonical %.4f | %d patterns | data %.0f MB, peak RSS increase "
                "%.0f MB (%.2fx data)\n",
                frames, median(total), 1e6 * median(total) / frames, median(head), median(align), median(setup),
                median(init), median(em), iterations, median(canonical), patterns, data_mb, peak_mb,
                peak_mb / data_mb);
    std::fflush(stdout);
  }
  return 0;
}
