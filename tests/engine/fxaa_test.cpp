// The FXAA pass (engine/fxaa_pass.h): images without edges stay as they are; the aliased edges of a
// rasterised polygon come closer to its exact (16×16 supersampled) coverage; the 1-sample face comes closer
// to the 4× MSAA face. Validation layer required, no messages allowed.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "common/error.h"
#include "engine_test_support.h"
#include "fxaa_harness.h"

using namespace dh;

namespace {

struct Vec2 {
  double x, y;
};

// A filled polygon of one premultiplied colour (rgb · coverage, coverage).
struct Shape {
  std::vector<Vec2> corners;  // pixels (x right, y down)
  float r, g, b;
};

// Even-odd rule: is (x, y) inside the polygon?
bool inside(const std::vector<Vec2>& poly, double x, double y) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2 a = poly[i], b = poly[j];
    if ((a.y > y) != (b.y > y) && x < a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y)) in = !in;
  }
  return in;
}

// The shapes over transparent black, W×H RGBA; each pixel's coverage from samples×samples points on a
// regular grid (1: the pixel centre only, i.e. a 1-sample rasteriser; 16: the reference).
std::vector<float> rasterise(const std::vector<Shape>& shapes, int width, int height, int samples) {
  std::vector<float> rgba(4 * size_t(width) * height, 0.0f);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (const Shape& s : shapes) {
        int hits = 0;
        for (int j = 0; j < samples; ++j)
          for (int i = 0; i < samples; ++i) hits += inside(s.corners, x + (i + 0.5) / samples, y + (j + 0.5) / samples);
        const float c = float(hits) / float(samples * samples);
        float* p = &rgba[4 * (size_t(y) * width + x)];
        p[0] += c * s.r, p[1] += c * s.g, p[2] += c * s.b, p[3] += c;
      }
  return rgba;
}

// A square of side 70 px turned by 6° (long, shallow staircases) and a triangle with edges at other angles.
std::vector<Shape> test_shapes() {
  std::vector<Shape> shapes(2);
  const double angle = 6.0 * std::numbers::pi / 180.0, half = 35.0;
  for (const Vec2 corner : {Vec2{-1, -1}, Vec2{1, -1}, Vec2{1, 1}, Vec2{-1, 1}})
    shapes[0].corners.push_back({56.0 + half * (corner.x * std::cos(angle) - corner.y * std::sin(angle)),
                                 64.0 + half * (corner.x * std::sin(angle) + corner.y * std::cos(angle))});
  shapes[0].r = 0.9f, shapes[0].g = 0.6f, shapes[0].b = 0.4f;
  shapes[1].corners = {{121.3, 18.7}, {181.1, 47.9}, {131.6, 110.2}};
  shapes[1].r = 0.25f, shapes[1].g = 0.5f, shapes[1].b = 0.9f;
  return shapes;
}

// Mean |a − b| over channels first .. 3 (RGBA) of the pixels where `mask` is set.
double mean_abs_error(const std::vector<float>& a, const std::vector<float>& b, const std::vector<bool>& mask,
                      int first = 0) {
  double sum = 0;
  size_t count = 0;
  for (size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) {
      for (int c = first; c < 4; ++c) sum += std::abs(a[4 * i + c] - b[4 * i + c]);
      count += 4 - first;
    }
  return count ? sum / double(count) : 0.0;
}

// Pixels with a pixel within `radius` (Chebyshev) for which `is_edge` holds.
std::vector<bool> near(int width, int height, int radius, const std::function<bool(size_t)>& is_edge) {
  std::vector<bool> mask(size_t(width) * height, false);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int dy = -radius; dy <= radius && !mask[size_t(y) * width + x]; ++dy)
        for (int dx = -radius; dx <= radius; ++dx) {
          const int u = x + dx, v = y + dy;
          if (u >= 0 && v >= 0 && u < width && v < height && is_edge(size_t(v) * width + u)) {
            mask[size_t(y) * width + x] = true;
            break;
          }
        }
  return mask;
}

bool fractional(float coverage) { return coverage > 1e-3f && coverage < 1.0f - 1e-3f; }

float max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  float d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

}  // namespace

TEST_CASE("fxaa: images without edges leave the pass unchanged") {
  test::ValidationGuard guard;
  {
    GpuContext ctx(test::test_gpu_options());
    const int w = 96, h = 64;
    test::FxaaHarness fxaa(ctx, w, h);
    // Transparent black, an opaque flat colour, and a gradient with a faint checker on it: its contrast
    // (< 0.02 in luma) is below the thresholds, and a pass that blurred would flatten the checker by ~0.01.
    std::vector<float> black(4 * w * h, 0.0f), flat(4 * w * h), textured(4 * w * h);
    for (int i = 0; i < w * h; ++i) {
      const int x = i % w, y = i / w;
      const float base = 0.15f + 0.4f * float(x) / w + 0.1f * float(y) / h + ((x + y) % 2 ? 0.006f : -0.006f);
      for (int c = 0; c < 3; ++c) {
        flat[4 * i + c] = 0.4f - 0.1f * c;
        textured[4 * i + c] = base * (1.0f - 0.2f * c);
      }
      flat[4 * i + 3] = textured[4 * i + 3] = 1.0f;
    }
    for (const auto* image : {&black, &flat, &textured}) {
      // The input as the pass sees it (half floats), against the output.
      std::vector<float> expected(image->size());
      for (size_t i = 0; i < expected.size(); ++i) expected[i] = glm::unpackHalf1x16(glm::packHalf1x16((*image)[i]));
      const float d = max_abs_diff(fxaa.run(*image), expected);
      INFO("max |Δ| = ", d);
      CHECK(d < 1e-3f);
    }
    // record() refuses a view it has no descriptor for (it would sample a stale image) and an extent its
    // marks buffer does not have.
    CHECK_THROWS_AS(fxaa.pass().record(VK_NULL_HANDLE, VK_NULL_HANDLE, VK_NULL_HANDLE, fxaa.extent(),
                                       {{0, 0}, fxaa.extent()}),
                    dh::Error);
    CHECK_THROWS_AS(fxaa.pass().record(VK_NULL_HANDLE, fxaa.input_view(), VK_NULL_HANDLE, {uint32_t(w + 1), uint32_t(h)},
                                       {{0, 0}, fxaa.extent()}),
                    dh::Error);
  }
  guard.check();
}

TEST_CASE("fxaa: aliased polygon edges come closer to the exact coverage, the rest is unchanged") {
  test::ValidationGuard guard;
  {
    GpuContext ctx(test::test_gpu_options());
    const int w = 192, h = 128;
    test::FxaaHarness fxaa(ctx, w, h);
    // At 1/30 of the brightness (dark hair against the background) the edges' contrast in linear
    // luminance (< 0.02) is below the thresholds; in sqrt luma (> 0.1) it is not.
    for (const float brightness : {1.0f, 1.0f / 30}) {
      CAPTURE(brightness);
      std::vector<Shape> shapes = test_shapes();
      for (Shape& s : shapes) s.r *= brightness, s.g *= brightness, s.b *= brightness;
      const std::vector<float> aliased = rasterise(shapes, w, h, 1);
      const std::vector<float> truth = rasterise(shapes, w, h, 16);
      const std::vector<float> smoothed = fxaa.run(aliased);

      auto edge = [&](size_t i) { return fractional(truth[4 * i + 3]); };
      const std::vector<bool> band = near(w, h, 1, edge);
      const std::vector<bool> close = near(w, h, 2, edge);
      const double before = mean_abs_error(aliased, truth, band);
      const double after = mean_abs_error(smoothed, truth, band);
      MESSAGE("polygon edges at brightness " << brightness << ": mean |error| 1 sample " << before << ", FXAA "
              << after << " (" << after / before << "x)");
      CHECK(after < 0.7 * before);
      // Coverage (alpha) is anti-aliased like the colour.
      CHECK(mean_abs_error(smoothed, truth, band, 3) < 0.7 * mean_abs_error(aliased, truth, band, 3));
      // Away from the edges (no partly covered pixel within 2 px) every pixel keeps its value.
      float far_change = 0;
      for (size_t i = 0; i < close.size(); ++i)
        for (int c = 0; c < 4 && !close[i]; ++c) far_change = std::max(far_change, std::abs(smoothed[4 * i + c] - aliased[4 * i + c]));
      CHECK(far_change < 1e-3f);
      // Over a part of the image only (a render area cutting through both shapes' edges), the pixels
      // inside it are those of the whole-image pass: the pass reads beyond the area, writes within it.
      const VkRect2D area{{40, 20}, {100, 80}};
      const std::vector<float> part = fxaa.run(aliased, area);
      float area_change = 0;
      for (int y = area.offset.y; y < area.offset.y + int(area.extent.height); ++y)
        for (int x = area.offset.x; x < area.offset.x + int(area.extent.width); ++x)
          for (int c = 0; c < 4; ++c) {
            const size_t k = 4 * (size_t(y) * w + x) + c;
            area_change = std::max(area_change, std::abs(part[k] - smoothed[k]));
          }
      CHECK(area_change == 0.0f);
    }
  }
  guard.check();
}

TEST_CASE("fxaa: the 1-sample face after FXAA is closer to the 4x MSAA face") {
  const DenseModel model = test::make_test_face();
  const std::vector<float> alpha = {0.6f, 0.5f, -0.3f};
  const int w = 256, h = 256;
  test::ValidationGuard guard;
  {
    HeadlessOptions options = test::test_render_options(w, h);
    options.data_channels = false;
    options.camera.view = CameraView::three_quarter;  // a nose and cheek silhouette as well as the outline
    options.msaa = 4;
    std::vector<float> msaa4;
    {
      HeadlessRenderer renderer(model, options);
      REQUIRE(renderer.samples() == VK_SAMPLE_COUNT_4_BIT);
      msaa4 = renderer.render(alpha).rgba;
    }
    options.msaa = 1;
    HeadlessRenderer renderer(model, options);
    REQUIRE(renderer.samples() == VK_SAMPLE_COUNT_1_BIT);
    const std::vector<float> single = renderer.render(alpha).rgba;
    std::vector<float> smoothed;
    {
      test::FxaaHarness fxaa(renderer.context(), w, h);
      smoothed = fxaa.run(single);
    }
    // The silhouette band: pixels within 1 px of a partly covered pixel of the 4× image.
    const std::vector<bool> band = near(w, h, 1, [&](size_t i) { return fractional(msaa4[4 * i + 3]); });
    const std::vector<bool> all(size_t(w) * h, true);
    const double band_before = mean_abs_error(single, msaa4, band), band_after = mean_abs_error(smoothed, msaa4, band);
    const double all_before = mean_abs_error(single, msaa4, all), all_after = mean_abs_error(smoothed, msaa4, all);
    MESSAGE("face vs 4x MSAA, mean |error|: silhouette band 1 sample " << band_before << ", FXAA " << band_after
            << " (" << band_after / band_before << "x); whole image " << all_before << ", FXAA " << all_after);
    CHECK(std::count(band.begin(), band.end(), true) > 200);  // the comparison has edges to look at
    CHECK(band_after < 0.8 * band_before);
    CHECK(all_after < all_before);
  }
  guard.check();
}
