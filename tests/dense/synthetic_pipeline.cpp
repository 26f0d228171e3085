#include "synthetic_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

namespace dh::test {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

const Pipeline& pipeline() {
  static const Pipeline p = [] {
    Pipeline r;
    r.set = make_synthetic_set({});
    r.set.model.triangles = (r.tri = triangulate_sparse_model(r.set.model)).triangles;
    const int d = static_cast<int>(r.set.scans.size());
    r.alpha.resize(d, r.set.model.mode_count());
    for (int i = 0; i < d; ++i) {
      const Mesh& m = r.set.scans[i].mesh;
      const MeshSurface surface(m.positions, m.triangles);
      const auto t0 = std::chrono::steady_clock::now();
      // These visemes are drawn from the model's own distribution (|α_k| ≲ 2σ_k), unlike scanned visemes
      // (up to ~12σ_k out on the sample): the Bayesian prior weight (noise variance, mm²) applies.
      ScanFitOptions fo;
      fo.prior_weight = 0.25;
      r.fits.push_back(fit_sparse_model_to_scan(r.set.model, surface, fo));
      std::printf("fit %d: %.3f s, %d iterations\n", i,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                  r.fits.back().iterations);
      RowMatrixX3f reg(m.vertex_count(), 3);
      for (int v = 0; v < m.vertex_count(); ++v)
        reg.row(v) =
            r.fits.back().to_head(m.positions.row(v).cast<double>().transpose()).cast<float>().transpose();
      r.registered.push_back(reg);
      r.alpha.row(i) = r.fits.back().alpha.transpose();
    }
    std::vector<TransferViseme> vis(d);
    for (int i = 0; i < d; ++i) {
      vis[i].sparse = r.set.model.shape(r.fits[i].alpha);
      vis[i].positions = &r.registered[i];
      vis[i].triangles = &r.set.scans[i].mesh.triangles;
    }
    auto t1 = std::chrono::steady_clock::now();
    r.matched = transfer_visemes(vis, 0, r.set.model.triangles);
    std::printf("transfer %.3f s\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
    t1 = std::chrono::steady_clock::now();
    r.dense = densify(r.matched, r.alpha, r.registered[0], r.set.scans[0].mesh.triangles);
    std::printf("densify %.3f s\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
    return r;
  }();
  return p;
}

std::vector<TransferViseme> transfer_input(const Pipeline& p) {
  std::vector<TransferViseme> vis(p.registered.size());
  for (size_t i = 0; i < vis.size(); ++i) {
    vis[i].sparse = p.set.model.shape(p.fits[i].alpha);
    vis[i].positions = &p.registered[i];
    vis[i].triangles = &p.set.scans[i].mesh.triangles;
    vis[i].name = "scan_" + std::to_string(i);
  }
  return vis;
}

}  // namespace dh::test
