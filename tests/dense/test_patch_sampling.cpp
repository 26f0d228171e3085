// Bilinear patch samples (offline/dense/patch_sampling.h): on an image whose texels follow a plane the
// samples and their derivatives are the plane's, exactly where the bilinear weights are; the fast path
// (four samples at a time, where the machine has AVX2) gives the single samples' numbers bit for bit, over
// patches of every length, across the border and for points far outside the image.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include "dense/patch_sampling.h"

using namespace dh;

namespace {

// Texel (x, y) holds a + b (x + ½) + c (y + ½): a plane through the texel centres.
GreyImage plane_image(int width, int height, double a, double b, double c) {
  GreyImage g{width, height, Texels(static_cast<size_t>(width) * height)};
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      g.px[static_cast<size_t>(y) * width + x] = static_cast<float>(a + b * (x + 0.5) + c * (y + 0.5));
  return g;
}

GreyImage noise_image(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  GreyImage g{width, height, Texels(static_cast<size_t>(width) * height)};
  for (float& v : g.px) v = u(rng);
  return g;
}

}  // namespace

TEST_CASE("patch sampling: a plane's texels give the plane's values and slope, with the slide's derivative") {
  // Small slopes so that the texels (floats) hold the plane to 1e-7.
  const double a = 0.2, b = 0.004, c = -0.003;
  const SampledImage image(plane_image(64, 48, a, b, c));
  PatchPlacement at;
  at.centre = {30.3, 20.7};
  at.A << 4.0, 0.5, -0.3, 3.5;  // texels per mm of offset
  at.U << 5.0, 0.2, 0.1, 4.5;   // texels per mm of slide
  std::vector<Eigen::Vector2d> offsets;
  for (int i = -4; i <= 4; ++i)
    for (int j = -4; j <= 4; ++j) offsets.emplace_back(0.4 * i, 0.37 * j);
  const size_t n = offsets.size();
  std::vector<double> value(n), d0(n), d1(n);
  sample_patch(image, at, offsets.data(), n, value.data(), d0.data(), d1.data());
  double worst = 0;
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d u = at.centre + at.A * offsets[k];
    worst = std::max(worst, std::abs(value[k] - (a + b * u.x() + c * u.y())));
    // d value / d t = Uᵀ (b, c)
    worst = std::max(worst, std::abs(d0[k] - (at.U(0, 0) * b + at.U(1, 0) * c)));
    worst = std::max(worst, std::abs(d1[k] - (at.U(0, 1) * b + at.U(1, 1) * c)));
  }
  MESSAGE("largest difference from the plane over 81 samples: " << worst);
  CHECK(worst < 1e-6);
  // Past the border the image repeats its edge texels: a point far to the left reads column 0's colour.
  double gx, gy;
  const double left = image.sample(-50.0, 10.5, &gx, &gy);
  CHECK(left == doctest::Approx(a + b * 0.5 + c * 10.5).epsilon(1e-6));
  CHECK(gx == 0.0);
}

TEST_CASE(
    "patch sampling: four at a time gives the single samples' numbers exactly, the border and NaN too") {
  const SampledImage image(noise_image(97, 61, 7));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> offset(-3, 3), centre(-10, 110);
  int compared = 0, mismatched = 0;
  for (size_t n : {1u, 3u, 4u, 5u, 49u, 81u, 127u}) {
    for (int trial = 0; trial < 20; ++trial) {
      PatchPlacement at;
      at.centre = {centre(rng), centre(rng) * 0.6};  // some patches across the border, some outside
      at.A << 6 * offset(rng), offset(rng), offset(rng), 6 * offset(rng);
      at.U << 5.0, 0.3, -0.2, 4.0;
      if (trial == 19) at.centre.x() = std::nan("");  // a patch that is not a number reads the border
      std::vector<Eigen::Vector2d> offsets(n);
      for (auto& o : offsets) o = {offset(rng), offset(rng)};
      std::vector<double> value(n), d0(n), d1(n);
      sample_patch(image, at, offsets.data(), n, value.data(), d0.data(), d1.data());
      for (size_t k = 0; k < n; ++k) {
        const Eigen::Vector2d u = at.centre + at.A * offsets[k];
        double gx, gy;
        const double v = image.sample(u.x(), u.y(), &gx, &gy);
        const double e0 = at.U(0, 0) * gx + at.U(1, 0) * gy, e1 = at.U(0, 1) * gx + at.U(1, 1) * gy;
        ++compared;
        mismatched += !(value[k] == v && d0[k] == e0 && d1[k] == e1);
        CHECK(std::isfinite(value[k]));
      }
    }
  }
  MESSAGE(compared << " samples compared, " << mismatched << " differ");
  CHECK(mismatched == 0);
}
