// The painted markers found on textured scans (dense/marker_dots.h), against the synthesized sample's truth:
// each marker's true point on each scan (its ICT triangle and barycentrics on the deformed face, placed in
// the scanner's frame as the scan was).
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <Eigen/QR>
#include <random>

#include "dense/marker_dot_fit.h"
#include "dense/marker_dots.h"
#include "synth/sample_dataset.h"

namespace dh {
namespace {

SampleDataset textured_sample(int texture_size) {
  SynthOptions o;
  o.assets_dir = default_assets_dir(std::filesystem::path(DENSEHEAD_SOURCE_DIR) / "assets");
  o.frames = 240;
  o.texture_size = texture_size;
  o.threads = 2;
  return synthesize_sample(o);
}

// A sparse model of 64 markers on a 10 mm grid with 3 orthonormal modes (σ 6, 4, 3 mm).
SparseModel grid_model() {
  SparseModel m;
  const int N = 64, q = 3;
  m.labels.resize(N);
  m.mean.resize(3 * N);
  for (int j = 0; j < N; ++j) m.mean.segment<3>(3 * j) << 10.0 * (j % 8), 10.0 * (j / 8), 0.0;
  std::mt19937 rng(4);
  std::normal_distribution<double> g;
  Eigen::MatrixXd random(3 * N, q);
  for (Eigen::Index i = 0; i < random.size(); ++i) random.data()[i] = g(rng);
  m.modes = Eigen::HouseholderQR<Eigen::MatrixXd>(random).householderQ() * Eigen::MatrixXd::Identity(3 * N, q);
  m.sigma = Eigen::Vector3d(6, 4, 3);
  return m;
}

// The markers' true points on scan `scan` (N × 3, the scan's frame and units).
Eigen::MatrixX3d true_marker_points(const SampleDataset& d, const SynthScan& scan) {
  const RowMatrixX3f x = d.face.deformed(scan.weights);
  Eigen::MatrixX3d out(d.layout.marker_count(), 3);
  for (int m = 0; m < d.layout.marker_count(); ++m) {
    const Eigen::Vector3d head =
        d.face.surface_point(x, d.layout.triangles[m], d.layout.barycentrics.row(m).transpose()).cast<double>();
    out.row(m) = (scan.units_per_mm * (scan.rotation * head + scan.translation)).transpose();
  }
  return out;
}

TEST_CASE("marker dots: every dot found on a textured scan lies at its marker's true point") {
  const SampleDataset d = textured_sample(512);
  const int N = d.layout.marker_count();
  int worst_found = N;
  double worst_median = 0, worst_max = 0;
  for (const SynthScan& scan : d.scans) {
    Mesh mesh = scan.mesh;
    mesh.texture = d.texture.image;
    const MarkerDots dots = detect_marker_dots(mesh, scan.units_per_mm);
    const Eigen::MatrixX3d truth = true_marker_points(d, scan);
    std::vector<double> error;
    for (Eigen::Index k = 0; k < dots.points.rows(); ++k)
      error.push_back((truth.rowwise() - dots.points.row(k)).rowwise().norm().minCoeff() / scan.units_per_mm);
    std::sort(error.begin(), error.end());
    const double median = error.empty() ? 1e9 : error[error.size() / 2], max = error.empty() ? 1e9 : error.back();
    std::printf("  scan %-4s %3d dots of %d markers (blobs %d: %d wrong size, %d off the scan, %d merged, %d hidden), "
                "error median %.3f mm, max %.3f mm\n",
                scan.label.c_str(), static_cast<int>(dots.points.rows()), N, dots.blobs, dots.wrong_size,
                dots.off_surface, dots.merged, dots.hidden, median, max);
    worst_found = std::min(worst_found, static_cast<int>(dots.points.rows()));
    worst_median = std::max(worst_median, median);
    worst_max = std::max(worst_max, max);
  }
  std::printf("marker dots (sample, 512² texture): at least %d of %d markers found per scan, error median ≤ %.3f mm, "
              "max %.3f mm\n", worst_found, N, worst_median, worst_max);
  // Measured: ≥ 174 of 209 per scan (the rest off the scan's border or holes, or hidden between the lips),
  // median ≤ 0.35 mm, max 1.32 mm; the same scans without their 0.3 mm noise: median ≤ 0.13, max 0.83 mm.
  CHECK(worst_found > 0.8 * N);
  CHECK(worst_median < 0.45);
  CHECK(worst_max < 1.6);
}

}  // namespace
}  // namespace dh

namespace dh {
namespace {

TEST_CASE("marker dot fit: the coefficients from the dots, with dots missing, stray dots and a poor start") {
  const SparseModel model = grid_model();
  const int N = model.marker_count();
  const Eigen::Vector3d truth(25, -15, 9);  // ~4σ, as scanned visemes lie
  const Eigen::MatrixX3d shape = model.shape(truth);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<Eigen::RowVector3d> dots;
  for (int j = 0; j < N; ++j)
    if (j % 7 != 3) dots.push_back(shape.row(j) + Eigen::RowVector3d(noise(rng), noise(rng), noise(rng)));  // 9 missing
  for (int k = 0; k < 4; ++k) dots.push_back(Eigen::RowVector3d(5.0 + 20 * k, 5.0, 8.0));  // paint elsewhere
  Eigen::MatrixX3d D(dots.size(), 3);
  for (size_t k = 0; k < dots.size(); ++k) D.row(static_cast<Eigen::Index>(k)) = dots[k];

  // The surface fit's α, off by (−12, 8, −6): the predicted markers 1–4 mm from their dots.
  const Eigen::Vector3d start = truth + Eigen::Vector3d(-12, 8, -6);
  const MarkerDotFitResult r = fit_sparse_model_to_dots(model, D, start);
  std::printf("marker dot fit: %d of %d markers matched in %d passes (%s), α error %.3f (start %.1f), rms %.3f mm\n",
              r.matched, N, r.passes, r.stop_reason.c_str(), (r.alpha - truth).norm(), (start - truth).norm(), r.rms_mm);
  REQUIRE(r.used);
  CHECK(r.matched == N - 9);
  CHECK((r.alpha - truth).norm() < 0.3);
  CHECK(r.rms_mm < 0.25);
  CHECK(r.stop_reason == "matches unchanged");
  for (int j = 0; j < N; ++j) {
    if (r.dot[j] < 0) continue;
    CHECK((D.row(r.dot[j]) - shape.row(j)).norm() < 0.6);  // its own dot
    CHECK(r.sparse.row(j) == D.row(r.dot[j]));             // the transfer's sparse mesh sits on it
  }

  // Too few dots: the surface fit stands.
  const MarkerDotFitResult few = fit_sparse_model_to_dots(model, D.topRows(10), start);
  CHECK_FALSE(few.used);
  CHECK(few.alpha == start);
  CHECK(few.stop_reason.find("too few dots") == 0);
}

TEST_CASE("marker dots: a scan without a texture has none, and a texture without white has none") {
  const SampleDataset d = textured_sample(64);
  Mesh mesh = d.scans[0].mesh;
  CHECK(detect_marker_dots(mesh).points.rows() == 0);  // no texture
  mesh.texture = d.texture.image;
  for (std::size_t i = 2; i < mesh.texture.pixels.size(); i += 3) mesh.texture.pixels[i] = 150;  // no blue: no white
  const MarkerDots none = detect_marker_dots(mesh);
  CHECK(none.blobs == 0);
  CHECK(none.points.rows() == 0);
}

}  // namespace
}  // namespace dh

#include "dense/marker_paint_removal.h"
#include "synth/skin_texture.h"

namespace dh {
namespace {

TEST_CASE("marker paint removal: the dots filled from the skin around them come close to the skin without paint") {
  const SampleDataset d = textured_sample(512);
  SkinTextureOptions clean_options;
  clean_options.size = 512;
  clean_options.seed = d.options.seed;
  clean_options.marker_radius_mm = 0;  // the same skin, never painted
  const Image clean = make_skin_texture(d.face, d.layout, clean_options).image;
  const Image& painted = d.texture.image;
  Image filled = painted;
  const PaintRemovalResult r = remove_marker_paint(&filled);
  double painted_error = 0, filled_error = 0;
  long footprint = 0, changed_outside = 0;
  for (std::size_t t = 0; t < painted.pixels.size() / 3; ++t) {
    const std::uint8_t* p = &painted.pixels[3 * t];
    const std::uint8_t* c = &clean.pixels[3 * t];
    const std::uint8_t* f = &filled.pixels[3 * t];
    const bool paint = p[0] != c[0] || p[1] != c[1] || p[2] != c[2];
    if (!paint) {
      // Outside the dots only their grown edge may change.
      changed_outside += (f[0] != p[0] || f[1] != p[1] || f[2] != p[2]);
      continue;
    }
    ++footprint;
    for (int k = 0; k < 3; ++k) painted_error += std::abs(p[k] - c[k]), filled_error += std::abs(f[k] - c[k]);
  }
  painted_error /= 3.0 * static_cast<double>(footprint);
  filled_error /= 3.0 * static_cast<double>(footprint);
  std::printf("marker paint removal (512²): %d dots, %d texels filled in %d sweeps; over the %ld painted texels the "
              "mean |error| against the unpainted skin is %.1f/255 painted, %.1f/255 filled; %ld texels changed "
              "outside them (the grown edge)\n",
              r.blobs, r.texels, r.sweeps, footprint, painted_error, filled_error, changed_outside);
  // Measured: 212 dots, 7692 texels; 57.5/255 painted, 2.4/255 filled.
  CHECK(r.blobs >= d.layout.marker_count() - 5);  // a dot split by a UV seam counts twice, one cut by the box less
  CHECK(r.kept_blobs == 0);
  CHECK(painted_error > 30);
  CHECK(filled_error < 0.15 * painted_error);
  CHECK(changed_outside < r.texels);
  for (const std::vector<int>& blob : paint_blobs(filled)) CHECK(static_cast<int>(blob.size()) > 4000);  // none left
}

}  // namespace
}  // namespace dh
