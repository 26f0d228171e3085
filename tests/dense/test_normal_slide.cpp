// The slide of a matched point towards where the scan faces the expected way (dense/normal_slide.h), on a
// cylinder of skin whose normal is known everywhere, and on a flat sheet, where the normal says nothing.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>

#include "dense/normal_slide.h"
#include "dense/normal_transfer.h"
#include "dense/ray_caster.h"

using namespace dh;

namespace {

// The cylinder x² + z² = R² around the y axis, y in [0, length], as a mesh: `angle_step_deg` between
// columns over ±`half_angle_deg` from +z, `step` mm between rows; its exact outward normals.
struct Cylinder {
  RowMatrixX3f positions, normals;
  RowMatrixX3i triangles;
};

Cylinder cylinder(double R, double half_angle_deg, double angle_step_deg, double length, double step) {
  const int columns = static_cast<int>(std::lround(2 * half_angle_deg / angle_step_deg)) + 1;
  const int rows = static_cast<int>(std::lround(length / step)) + 1;
  Cylinder c;
  c.positions.resize(columns * rows, 3);
  c.normals.resize(columns * rows, 3);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      const double theta = (-half_angle_deg + i * angle_step_deg) * M_PI / 180;
      c.normals.row(j * columns + i) << static_cast<float>(std::sin(theta)), 0.f,
          static_cast<float>(std::cos(theta));
      c.positions.row(j * columns + i) << static_cast<float>(R * std::sin(theta)),
          static_cast<float>(j * step), static_cast<float>(R * std::cos(theta));
    }
  c.triangles.resize(2 * (columns - 1) * (rows - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < rows; ++j)
    for (int i = 0; i + 1 < columns; ++i) {
      const int a = j * columns + i, b = a + 1, d = a + columns, e = d + 1;
      c.triangles.row(f++) << a, d, e;  // outward (+z at θ = 0)
      c.triangles.row(f++) << a, e, b;
    }
  return c;
}

// The point of the cylinder at angle θ (radians from +z) and height y, crossed along its normal.
ScanPoint on_cylinder(const RayCaster& caster, double R, double theta, double y) {
  const Eigen::Vector3d n(std::sin(theta), 0, std::cos(theta));
  const Eigen::Vector3d p = Eigen::Vector3d(0, y, 0) + R * n;
  ScanPoint s;
  const float t = caster.nearest_crossing((p + 0.5 * n).cast<float>(), n.cast<float>(), 2.f, &s.triangle);
  REQUIRE(!std::isnan(t));
  s.hit = p + 0.5 * n + static_cast<double>(t) * n;
  s.point = s.hit;
  return s;
}

}  // namespace

TEST_CASE("the slide moves a point along a curved scan towards its expected normal, as far as E(t) says") {
  const double R = 5.0;  // mm: a lip's or a nostril's curvature
  const Cylinder c = cylinder(R, 60, 0.5, 10, 0.25);
  const RayCaster caster(c.positions, c.triangles);
  const SlideSurface scan{&caster, &c.positions, &c.triangles, &c.normals, &c.normals};
  const NormalSlideOptions options;  // σ_a 12°, σ_d 1.5 mm
  // Start at θ = 0; the normal says the point belongs 1 mm further round (θ* = 1/R).
  const ScanPoint start = on_cylinder(caster, R, 0, 5);
  const double target = 1.0 / R;
  const Eigen::Vector3d expected(std::sin(target), 0, std::cos(target));
  const ScanPoint slid = slide_towards_normal(start, expected, scan, options);
  // E(t) = ((t − t*)/R)²/σ_a² + t²/σ_d² along the circumference: t = t* / (1 + R²σ_a²/σ_d²).
  const double sa = options.angle_deg * M_PI / 180, sd = options.distance_mm;
  const double expected_arc = 1.0 / (1 + R * R * sa * sa / (sd * sd));
  const double arc = R * std::atan2(slid.point.x(), slid.point.z());
  std::printf(
      "slide on a cylinder of radius %.0f mm towards a normal 1 mm round: %.3f mm (E(t)'s minimum %.3f), "
      "%.4f mm off the surface, %.4f mm along the axis\n",
      R, arc, expected_arc, std::abs(std::hypot(slid.point.x(), slid.point.z()) - R),
      std::abs(slid.point.y() - 5));
  CHECK(expected_arc > 0.5);  // the check below is about a real move
  CHECK(std::abs(arc - expected_arc) < 0.03);
  CHECK(std::abs(std::hypot(slid.point.x(), slid.point.z()) - R) < 0.01);  // on the scan
  CHECK(std::abs(slid.point.y() - 5) < 1e-3);                              // not along the axis
  CHECK(slid.triangle >= 0);

  // The other way round, from the other side: the same distance back.
  const ScanPoint back = slide_towards_normal(on_cylinder(caster, R, 2 * target, 5), expected, scan, options);
  CHECK(std::abs((2.0 - R * std::atan2(back.point.x(), back.point.z())) - expected_arc) < 0.03);

  // Where the scan already faces the expected way, the point stays; with the slide off, or no expected
  // normal, it is returned as it came.
  const ScanPoint there = on_cylinder(caster, R, target, 5);
  CHECK((slide_towards_normal(there, expected, scan, options).point - there.point).norm() < 0.01);
  NormalSlideOptions off;
  off.angle_deg = 0;
  CHECK((slide_towards_normal(start, expected, scan, off).point - start.point).norm() == 0);
  CHECK((slide_towards_normal(start, Eigen::Vector3d::Zero(), scan, options).point - start.point).norm() ==
        0);

  // More trust in the normal (a larger σ_d for the same σ_a) goes further, never past the target.
  NormalSlideOptions trusting;
  trusting.distance_mm = 6;
  trusting.steps = 4;
  const ScanPoint far = slide_towards_normal(start, expected, scan, trusting);
  const double far_arc = R * std::atan2(far.point.x(), far.point.z());
  CHECK(far_arc > arc);
  CHECK(far_arc < 1.0 + 0.01);
}

TEST_CASE("on a flat scan the normal says nothing of where along the skin a point lies: it stays") {
  const Cylinder flat = [] {  // a plane z = 0 as a cylinder of huge radius would be; built directly
    Cylinder c;
    const int n = 41;
    c.positions.resize(n * n, 3);
    c.normals.resize(n * n, 3);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        c.positions.row(j * n + i) << 0.25f * static_cast<float>(i), 0.25f * static_cast<float>(j), 0.f;
        c.normals.row(j * n + i) << 0.f, 0.f, 1.f;
      }
    c.triangles.resize(2 * (n - 1) * (n - 1), 3);
    int f = 0;
    for (int j = 0; j + 1 < n; ++j)
      for (int i = 0; i + 1 < n; ++i) {
        const int a = j * n + i;
        c.triangles.row(f++) << a, a + 1, a + n + 1;
        c.triangles.row(f++) << a, a + n + 1, a + n;
      }
    return c;
  }();
  const RayCaster caster(flat.positions, flat.triangles);
  const SlideSurface scan{&caster, &flat.positions, &flat.triangles, &flat.normals, &flat.normals};
  ScanPoint start;
  start.hit = start.point = Eigen::Vector3d(5, 5, 0);
  caster.nearest_crossing(Eigen::Vector3f(5, 5, 1), Eigen::Vector3f(0, 0, -1), 2.f, &start.triangle);
  REQUIRE(start.triangle >= 0);
  const Eigen::Vector3d tilted = Eigen::Vector3d(0.3, 0, 1).normalized();  // 17° off: no place here faces so
  const ScanPoint slid = slide_towards_normal(start, tilted, scan, NormalSlideOptions{});
  CHECK((slid.point - start.point).norm() < 1e-6);
}
