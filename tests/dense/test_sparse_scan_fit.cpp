// ctest: one-process, group=synthetic-face
// The sparse model fitted to a scan (dense/sparse_scan_fit.h, paper §4.2) on the synthetic face (fixture:
// synthetic_pipeline.h): rigid transforms recovered from arbitrary poses, a uniform scale, a scan that is no
// face.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdio>

#include "dense/sparse_scan_fit.h"
#include "synthetic_pipeline.h"

using namespace dh;
using namespace dh::test;

TEST_CASE("ICP recovers each scan's rigid transform from an arbitrary pose") {
  const Pipeline& p = pipeline();
  double worst_rot = 0, worst_t = 0;
  for (size_t i = 0; i < p.fits.size(); ++i) {
    const auto& f = p.fits[i];
    const auto& s = p.set.scans[i];
    const double rot = test::rotation_error_degrees(f.rotation, s.rotation);
    const double tr = (f.translation - s.translation).norm();
    worst_rot = std::max(worst_rot, rot), worst_t = std::max(worst_t, tr);
    CHECK_MESSAGE(f.ok, "scan " << i << " rms " << f.rms << " inliers " << f.inlier_fraction);
    CHECK(rot < 0.5);
    CHECK(tr < 1.0);
  }
  std::printf("ICP (synthetic, %zu scans): worst rotation error %.4f deg, worst translation error %.4f mm\n",
              p.fits.size(), worst_rot, worst_t);
}

TEST_CASE("ICP with a uniform scale finds scans in centimetres") {
  test::SyntheticOptions o;
  o.scans = 2;
  o.scale = 0.1;
  o.seed = 9;
  const SyntheticSet set = test::make_synthetic_set(o);
  ScanFitOptions fo;
  fo.estimate_scale = true;
  for (const auto& s : set.scans) {
    const MeshSurface surface(s.mesh.positions, s.mesh.triangles);
    const ScanFitResult f = fit_sparse_model_to_scan(set.model, surface, fo);
    CHECK(f.ok);
    CHECK(f.scale == doctest::Approx(0.1).epsilon(0.003));
    CHECK(test::rotation_error_degrees(f.rotation, s.rotation) < 0.5);
    CHECK((f.translation - s.translation).norm() / 0.1 < 1.0);
  }
}

TEST_CASE("a scan that does not overlap the face fails its fit") {
  // A flat plate 300 mm wide: markers find no face-shaped surface.
  const SyntheticSet& set = pipeline().set;
  Mesh plate;
  const int n = 60;
  plate.positions.resize(n * n, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) plate.positions.row(i * n + j) << i * 5.0f, j * 5.0f, 0.0f;
  plate.triangles.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      plate.triangles.row(f++) << i * n + j, (i + 1) * n + j, i * n + j + 1;
      plate.triangles.row(f++) << (i + 1) * n + j, (i + 1) * n + j + 1, i * n + j + 1;
    }
  const ScanFitResult r =
      fit_sparse_model_to_scan(set.model, MeshSurface(plate.positions, plate.triangles), {});
  CHECK_FALSE(r.ok);
}
