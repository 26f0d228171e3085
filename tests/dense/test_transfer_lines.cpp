// The transfer's lines (dense/normal_transfer.h) on a flat sheet of skin with known motion: the markers'
// gradients against the plain affine transfer, the normal agreement test, the smoothed normals it compares;
// and the densification taking a refused crossing back where a vertex has too few entries (densify.h).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "common/mesh_normals.h"
#include "dense/densify.h"
#include "dense/normal_transfer.h"

using namespace dh;

namespace {

using Motion = std::function<Eigen::Vector3d(const Eigen::Vector3d&)>;

// A flat sheet z = 0 over [0, size]² mm, `step` mm between vertices, triangles counter-clockwise from +z.
struct Sheet {
  RowMatrixX3f positions;
  RowMatrixX3i triangles;
};

Sheet flat_sheet(double size, double step) {
  const int n = static_cast<int>(std::lround(size / step)) + 1;
  Sheet s;
  s.positions.resize(n * n, 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) s.positions.row(j * n + i) << static_cast<float>(i * step), static_cast<float>(j * step), 0.f;
  s.triangles.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      s.triangles.row(f++) << a, b, d;
      s.triangles.row(f++) << a, d, c;
    }
  return s;
}

// Markers on the same kind of grid, `spacing` mm apart, and their triangles.
struct Markers {
  Eigen::MatrixX3d positions;
  SparseTriangles triangles;
};

Markers marker_grid(double size, double spacing) {
  const Sheet s = flat_sheet(size, spacing);
  return {s.positions.cast<double>(), s.triangles};
}

RowMatrixX3f moved(const RowMatrixX3f& p, const Motion& motion) {
  RowMatrixX3f out(p.rows(), 3);
  for (Eigen::Index v = 0; v < p.rows(); ++v)
    out.row(v) = motion(p.row(v).cast<double>().transpose()).cast<float>().transpose();
  return out;
}

Eigen::MatrixX3d moved(const Eigen::MatrixX3d& p, const Motion& motion) {
  Eigen::MatrixX3d out(p.rows(), 3);
  for (Eigen::Index v = 0; v < p.rows(); ++v) out.row(v) = motion(p.row(v).transpose()).transpose();
  return out;
}

// The sheet and its markers moved by `motion` (the scan: `scan_positions`, default the sheet moved), matched
// back onto the reference sheet; the RMS of the entries against the moved sheet, over the vertices at least
// `margin` mm inside the border.
struct TransferOnSheet {
  MatchedVisemes matched;
  double rms_mm = 0;
  int entries = 0;
};

TransferOnSheet transfer_on_sheet(const Motion& motion, const NormalTransferOptions& options,
                                  const RowMatrixX3f* scan_positions = nullptr, double margin = 15) {
  const double size = 100;
  const Sheet sheet = flat_sheet(size, 1.0);
  const Markers markers = marker_grid(size, 12.5);
  const RowMatrixX3f truth = moved(sheet.positions, motion);
  const RowMatrixX3f& scan = scan_positions ? *scan_positions : truth;
  std::vector<TransferViseme> visemes(2);
  visemes[0] = {markers.positions, &sheet.positions, &sheet.triangles, "reference"};
  visemes[1] = {moved(markers.positions, motion), &scan, &sheet.triangles, "moved"};
  TransferOnSheet r;
  r.matched = transfer_visemes(visemes, 0, markers.triangles, options, 1);
  double sum = 0;
  for (Eigen::Index v = 0; v < sheet.positions.rows(); ++v) {
    const Eigen::Vector3f p = sheet.positions.row(v).transpose();
    if (!r.matched.present[1][v] || p.x() < margin || p.y() < margin || p.x() > size - margin || p.y() > size - margin)
      continue;
    sum += (r.matched.positions[1].row(v) - truth.row(v).cast<double>()).squaredNorm();
    ++r.entries;
  }
  r.rms_mm = std::sqrt(sum / std::max(1, r.entries));
  return r;
}

NormalTransferOptions with_gradients(bool on) {
  NormalTransferOptions o;
  o.blend_marker_gradients = on;
  return o;
}

}  // namespace

TEST_CASE("transfer lines: the markers' gradients follow an affine motion as the facets do, and a bending one closer") {
  // An affine stretch and shear of the sheet: the facets carry it exactly; the gradients' ridge shrinks
  // each gradient's departure from the identity by a percent or two.
  const Eigen::Matrix3d A = (Eigen::Matrix3d() << 1.05, 0.10, 0, 0, 0.95, 0, 0, 0, 1).finished();
  const Motion affine = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(A * p + Eigen::Vector3d(2, -1, 0)); };
  const TransferOnSheet affine_plain = transfer_on_sheet(affine, with_gradients(false));
  const TransferOnSheet affine_blend = transfer_on_sheet(affine, with_gradients(true));
  // A motion whose gradient changes across the sheet (the skin stretching more towards one side).
  const Motion bending = [](const Eigen::Vector3d& p) {
    return Eigen::Vector3d(p.x() + 0.004 * (p.x() * p.x() - p.y() * p.y()), p.y() + 0.008 * p.x() * p.y(), 0);
  };
  const TransferOnSheet bent_plain = transfer_on_sheet(bending, with_gradients(false));
  const TransferOnSheet bent_blend = transfer_on_sheet(bending, with_gradients(true));
  std::printf("transfer lines: affine motion %.5f mm (facets) / %.5f mm (gradients); bending %.4f / %.4f mm RMS, "
              "%d entries\n",
              affine_plain.rms_mm, affine_blend.rms_mm, bent_plain.rms_mm, bent_blend.rms_mm, bent_blend.entries);
  CHECK(affine_plain.entries > 4000);
  CHECK(bent_blend.entries == bent_plain.entries);
  CHECK(affine_plain.rms_mm < 1e-4);
  CHECK(affine_blend.rms_mm < 0.02);
  // The facets' error is second order in the marker spacing (0.15 mm here); the mean of the facets and the
  // corners' extrapolations is exact on this quadratic motion (0.002 mm).
  CHECK(bent_plain.rms_mm > 0.1);
  CHECK(bent_blend.rms_mm < 0.05 * bent_plain.rms_mm);
  // The corners' extrapolations alone err as much as the facets, the other way.
  NormalTransferOptions alone = with_gradients(true);
  alone.gradient_share = 1;
  const TransferOnSheet bent_alone = transfer_on_sheet(bending, alone);
  CHECK(bent_alone.rms_mm == doctest::Approx(bent_plain.rms_mm).epsilon(0.1));
  // Nothing is refused on a flat sheet: its normal is the one expected everywhere.
  for (const NormalTransferOptions& o : {with_gradients(false), with_gradients(true)}) {
    const TransferOnSheet r = transfer_on_sheet(bending, o);
    CHECK(std::count(r.matched.refused[1].begin(), r.matched.refused[1].end(), 1) == 0);
  }
}

TEST_CASE("transfer lines: a crossing where the scan's normal turns from the expected one is refused") {
  // The scan has a bump the markers do not see: 4 mm high, σ 4 mm, around (50, 50), its flanks leaning up
  // to 31° from +z. The sheet is otherwise flat, so the median angle is ~0 and the limit is its floor
  // (NormalTransferOptions::min_normal_angle_deg, 10°).
  const Motion still = [](const Eigen::Vector3d& p) { return p; };
  const Sheet sheet = flat_sheet(100, 1.0);
  RowMatrixX3f rippled = sheet.positions;
  const auto from_centre = [](float x, float y) { return std::hypot(x - 50.f, y - 50.f); };
  const auto in_disc = [&](float x, float y) { return from_centre(x, y) < 14.f; };
  for (Eigen::Index v = 0; v < rippled.rows(); ++v) {
    const float r = from_centre(rippled(v, 0), rippled(v, 1));
    rippled(v, 2) = 4.f * std::exp(-r * r / 32.f);
  }
  const TransferOnSheet tested = transfer_on_sheet(still, {}, &rippled);
  NormalTransferOptions off;
  off.normal_agreement_factor = 0;
  const TransferOnSheet untested = transfer_on_sheet(still, off, &rippled);
  const RowMatrixX3f normals = vertex_normals(rippled, sheet.triangles);
  int refused = 0, refused_outside = 0, steep = 0, steep_refused = 0;
  for (Eigen::Index v = 0; v < rippled.rows(); ++v) {
    const bool inside = in_disc(rippled(v, 0), rippled(v, 1));
    const bool r = tested.matched.refused[1][v];
    refused += r;
    refused_outside += r && !inside;
    CHECK_FALSE((r && tested.matched.present[1][v]));  // a refused crossing is no entry
    // Where the bump's own normal leans more than 20° from +z.
    const double lean = std::acos(std::clamp(static_cast<double>(normals(v, 2)), -1.0, 1.0)) * 180 / M_PI;
    if (lean > 20) ++steep, steep_refused += r;
  }
  std::printf("transfer lines: %d crossings refused on the bump (%d outside it), %d of its %d steep vertices\n",
              refused, refused_outside, steep_refused, steep);
  CHECK(refused > 50);
  CHECK(refused_outside == 0);
  CHECK(steep > 50);
  CHECK(steep_refused >= 0.9 * steep);
  CHECK(std::count(untested.matched.refused[1].begin(), untested.matched.refused[1].end(), 1) == 0);
  // The hit rate counts a refused crossing (the line met the scan): both runs meet it as often.
  CHECK(tested.matched.hit_rate[1] == doctest::Approx(untested.matched.hit_rate[1]));
}

TEST_CASE("transfer lines: smoothed vertex normals and the normal at a hit") {
  const Sheet sheet = flat_sheet(20, 1.0);
  RowMatrixX3f noisy = sheet.positions;
  for (Eigen::Index v = 0; v < noisy.rows(); ++v)  // a deterministic ±0.15 mm roughness
    noisy(v, 2) = 0.15f * std::sin(static_cast<float>(v) * 12.9898f);
  const RowMatrixX3f raw = vertex_normals(noisy, sheet.triangles);
  CHECK((smoothed_vertex_normals(sheet.triangles, raw, 0).array() == raw.array()).all());
  const RowMatrixX3f smooth = smoothed_vertex_normals(sheet.triangles, raw, 3);
  double raw_lean = 0, smooth_lean = 0;
  for (Eigen::Index v = 0; v < raw.rows(); ++v) {
    CHECK(smooth.row(v).norm() == doctest::Approx(1.0).epsilon(1e-5));
    raw_lean += std::acos(std::min(1.0f, raw(v, 2))), smooth_lean += std::acos(std::min(1.0f, smooth(v, 2)));
  }
  std::printf("transfer lines: mean lean from +z %.2f° raw, %.2f° over 3 rings\n", raw_lean / raw.rows() * 180 / M_PI,
              smooth_lean / raw.rows() * 180 / M_PI);
  CHECK(smooth_lean < 0.4 * raw_lean);
  // At a corner of a triangle: that vertex's normal; at an edge's middle: the two ends' blend, unit.
  const int f = 10, a = sheet.triangles(f, 0), b = sheet.triangles(f, 1);
  const Eigen::Vector3d at_a = normal_at_hit(noisy.row(a).cast<double>().transpose(), f, noisy, sheet.triangles, raw);
  CHECK((at_a - raw.row(a).cast<double>().transpose()).norm() < 1e-5);
  const Eigen::Vector3d mid = 0.5 * (noisy.row(a) + noisy.row(b)).cast<double>().transpose();
  const Eigen::Vector3d expected = (raw.row(a) + raw.row(b)).cast<double>().transpose().normalized();
  CHECK((normal_at_hit(mid, f, noisy, sheet.triangles, raw) - expected).norm() < 1e-4);
  CHECK(normal_at_hit(mid, -1, noisy, sheet.triangles, raw).squaredNorm() == 0);
}

TEST_CASE("densify takes a refused crossing back only where a vertex would have too few entries without it") {
  // 4 visemes of a flat sheet moving along z with β (2 modes): min_visemes = q + 2 = 4, every viseme.
  const Sheet sheet = flat_sheet(10, 1.0);
  const Eigen::Index V = sheet.positions.rows();
  const Eigen::MatrixXd beta = (Eigen::MatrixXd(4, 2) << 0, 0, 1, 0, 0, 1, 1, 2).finished();
  MatchedVisemes m;
  m.coordinates.assign(V, FacetCoordinates{0});
  m.on_rim.assign(V, 0);
  m.inner_lip.assign(V, 0);
  for (int i = 0; i < 4; ++i) {
    Eigen::MatrixX3d p = sheet.positions.cast<double>();
    p.col(2).setConstant(0.5 * beta(i, 0) + 0.25 * beta(i, 1));
    m.positions.push_back(p);
    m.present.emplace_back(V, 1);
    m.refused.emplace_back(V, 0);
  }
  const int one = 12, two = 40, missed = 60;  // a vertex with one refused crossing, one with two, one missed twice
  m.present[1][one] = 0, m.refused[1][one] = 1;
  m.present[1][two] = m.present[2][two] = 0, m.refused[1][two] = m.refused[2][two] = 1;
  m.present[1][missed] = m.present[2][missed] = 0;
  DensifyOptions o;
  o.extension_length_mm = 0;
  const DensifyResult r = densify(m, beta, sheet.positions, sheet.triangles, o);
  CHECK(r.restored_refused == 1);
  CHECK(r.restored[1][one] == 1);
  CHECK(r.present[1][one] == 1);
  CHECK(r.solved[one] == 1);
  CHECK(r.restored[1][two] == 0);
  CHECK(r.solved[two] == 0);  // refused in 2 of 4: left to the extension and the second pass
  CHECK(r.solved[0] == 1);
  CHECK(r.solved[missed] == 0);
  CHECK(r.modes(3 * one + 2, 0) == doctest::Approx(0.5));
  CHECK(r.modes(3 * one + 2, 1) == doctest::Approx(0.25));
}
