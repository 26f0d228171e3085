// The face pass: golden image, locality of a mode's effect, attachments, overlays, validation and leaks.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "common/error.h"
#include "engine_test_support.h"
#include "formats/mesh_io.h"
#include "screen_bounds.h"
#include "srgb_image.h"
#include "vk_check.h"

using namespace dh;
namespace fs = std::filesystem;

namespace {

const fs::path kGolden = fs::path(DENSEHEAD_SOURCE_DIR) / "tests/engine/golden/test_face_256.png";
const std::vector<float> kGoldenAlpha = {0.6f, 0.5f, -0.3f};

// Pixel of a model point under the renderer's camera (x right, y down).
glm::vec2 project(const HeadlessRenderer& r, glm::vec3 p, int width, int height) {
  const glm::vec4 clip = r.camera().proj * r.camera().view * glm::vec4(p, 1.0f);
  return {(clip.x / clip.w * 0.5f + 0.5f) * width, (clip.y / clip.w * 0.5f + 0.5f) * height};
}

// Mean |Δ| of the sRGB colour (0..255) in a square window around `centre`.
double window_change(const Image& a, const Image& b, glm::vec2 centre, int half) {
  double sum = 0;
  int count = 0;
  for (int y = int(centre.y) - half; y <= int(centre.y) + half; ++y)
    for (int x = int(centre.x) - half; x <= int(centre.x) + half; ++x) {
      if (x < 0 || y < 0 || x >= a.width || y >= a.height) continue;
      for (int c = 0; c < 3; ++c) sum += std::abs(int(a.pixels[(y * a.width + x) * 3 + c]) - int(b.pixels[(y * b.width + x) * 3 + c]));
      count += 3;
    }
  return count ? sum / count : 0.0;
}

// A sparse model of two markers (mean positions a and b, mm) on the test face's 3 modes: the jaw mode
// (0) moves marker A down by 14 mm.
SparseModel two_markers(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  SparseModel sparse;
  sparse.labels = {"A", "B"};
  sparse.mean.resize(6);
  sparse.mean << a, b;
  sparse.modes = Eigen::MatrixXd::Zero(6, 3);
  sparse.modes(1, 0) = -14;
  sparse.sigma = Eigen::VectorXd::Ones(3);
  return sparse;
}

fs::path output_dir() {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "engine";
  fs::create_directories(dir);
  return dir;
}

}  // namespace

TEST_CASE("golden image of a fixed frame") {
  test::ValidationGuard guard;
  {
    const DenseModel model = test::make_test_face();
    HeadlessRenderer renderer(model, test::test_render_options(256, 256));
    const Image actual = srgb8_image(renderer.render(kGoldenAlpha), false);
    test::check_golden(actual, kGolden, output_dir(), "golden");
  }
  guard.check();
}

TEST_CASE("one coefficient changes the mouth region and not the forehead") {
  test::ValidationGuard guard;
  {
    const DenseModel model = test::make_test_face();
    const int w = 192, h = 192;
    HeadlessRenderer renderer(model, test::test_render_options(w, h));
    const Image neutral = srgb8_image(renderer.render(std::vector<float>{0, 0, 0}), false);
    const Image jaw = srgb8_image(renderer.render(std::vector<float>{1.5f, 0, 0}), false);
    // Points on the surface of the test face (z from its height field, roughly).
    const glm::vec2 mouth = project(renderer, {0.0f, -52.0f, 50.0f}, w, h);
    const glm::vec2 forehead = project(renderer, {0.0f, 60.0f, 45.0f}, w, h);
    const double mouth_change = window_change(neutral, jaw, mouth, 6);
    const double forehead_change = window_change(neutral, jaw, forehead, 6);
    INFO("mouth change ", mouth_change, ", forehead change ", forehead_change);
    CHECK(mouth_change > 5.0);
    CHECK(forehead_change == 0.0);
  }
  guard.check();
}

TEST_CASE("attachments: coverage and camera distance and camera-space normals") {
  test::ValidationGuard guard;
  {
    const DenseModel model = test::make_test_face();
    const int w = 96, h = 96;
    HeadlessRenderer renderer(model, test::test_render_options(w, h));
    CHECK(renderer.samples() == VK_SAMPLE_COUNT_4_BIT);  // lavapipe supports 4x MSAA
    const FrameImages f = renderer.render(std::vector<float>{0, 0, 0});
    REQUIRE(f.rgba.size() == size_t(4 * w * h));
    // Corner: background. Centre (nose tip region): covered, finite distance, normal towards the camera.
    CHECK(f.rgba[3] == 0.0f);
    CHECK(std::isinf(f.distance[0]));
    const size_t c = size_t(h / 2) * w + w / 2;
    CHECK(f.rgba[4 * c + 3] == doctest::Approx(1.0f));
    // Distance at the centre pixel equals |eye - surface point| along the central ray: compare with the
    // surface point of the height field under it (x ≈ 0, y ≈ centre of the box).
    const glm::vec3 eye = renderer.camera().eye;
    CHECK(f.distance[c] > 0.0f);
    CHECK(f.distance[c] < eye.z);                  // in front of the z = 0 plane...
    CHECK(f.distance[c] > eye.z - 80.0f);          // ...and behind the nose tip (z ≤ 78)
    const float nz = f.normal[3 * c + 2];
    CHECK(nz > 0.7f);  // the front of the face looks at the camera
    const float len = std::sqrt(f.normal[3 * c] * f.normal[3 * c] + f.normal[3 * c + 1] * f.normal[3 * c + 1] + nz * nz);
    CHECK(len == doctest::Approx(1.0f).epsilon(0.01));
    // A point on the face's right side (+x) has a normal pointing right in camera space.
    const glm::vec2 side = project(renderer, {55.0f, 0.0f, 40.0f}, w, h);
    const size_t s = size_t(side.y) * w + size_t(side.x);
    CHECK(f.normal[3 * s] > 0.3f);
  }
  guard.check();
}

TEST_CASE("frames in flight and the colour-only target give the pictures of one frame at a time") {
  const DenseModel model = test::make_test_face();
  const std::vector<std::vector<float>> alphas = {{0, 0, 0}, {1.5f, 0, 0}, {0, 1.0f, 0.8f}, {-0.7f, 0.4f, 0}};
  test::ValidationGuard guard;
  {
    HeadlessRenderer full(model, test::test_render_options(96, 96));
    std::vector<FrameImages> sequential;
    for (const auto& a : alphas) sequential.push_back(full.render(a));
    // Pipelined: frame i + 1 is submitted before frame i is collected (two command buffers, two host copies).
    std::vector<FrameImages> pipelined(alphas.size());
    int slot = full.submit(alphas[0], true);
    for (size_t i = 0; i < alphas.size(); ++i) {
      const int next = i + 1 < alphas.size() ? full.submit(alphas[i + 1], true) : -1;
      pipelined[i] = full.collect(slot);
      slot = next;
    }
    // A colour-only target (PNG path): same colour, no data channels.
    HeadlessOptions color_options = test::test_render_options(96, 96);
    color_options.data_channels = false;
    HeadlessRenderer color(model, color_options);
    for (size_t i = 0; i < alphas.size(); ++i) {
      CAPTURE(i);
      REQUIRE(pipelined[i].rgba.size() == sequential[i].rgba.size());
      CHECK(pipelined[i].rgba == sequential[i].rgba);
      CHECK(pipelined[i].normal == sequential[i].normal);
      CHECK(pipelined[i].distance == sequential[i].distance);
      const FrameImages c = color.render(alphas[i]);
      CHECK(c.normal.empty());
      CHECK(c.distance.empty());
      REQUIRE(c.rgba.size() == sequential[i].rgba.size());
      float max_diff = 0;
      for (size_t k = 0; k < c.rgba.size(); ++k) max_diff = std::max(max_diff, std::abs(c.rgba[k] - sequential[i].rgba[k]));
      CHECK(max_diff < 1e-3f);  // same shading code (face_shading.h), half-float outputs
    }
    // The frames differ (the comparison above is not trivially true).
    CHECK(sequential[0].rgba != sequential[1].rgba);
    // A readback slot must be collected before it is reused.
    const int s0 = full.submit(alphas[0], true);
    full.submit(alphas[1], true);
    CHECK_THROWS_AS(full.submit(alphas[2], true), dh::Error);
    full.collect(s0);
  }
  guard.check();
}

TEST_CASE("camera views and overlays render without validation messages") {
  test::ValidationGuard guard;
  {
    DenseModel model = test::make_test_face(20, 24);
    model.sparse = two_markers({0, -45, 60}, {20, 0, 70});
    for (const char* view : {"front", "three-quarter", "profile"}) {
      HeadlessOptions options = test::test_render_options(64, 64);
      options.camera.view = parse_camera_view(view);
      options.wireframe = true;
      options.markers = true;
      HeadlessRenderer renderer(model, options);
      const FrameImages f = renderer.render(std::vector<float>{0.5f, 0, 0});
      double covered = 0;
      for (int i = 0; i < 64 * 64; ++i) covered += f.rgba[4 * i + 3];
      INFO(view);
      CHECK(covered > 0.1 * 64 * 64);  // the face is framed, whatever the view
    }
    CHECK_THROWS_WITH_AS(parse_camera_view("top"), doctest::Contains("front, three-quarter, profile or mouth"), dh::Error);
  }
  guard.check();
}

TEST_CASE("the render area clipped to the shape's screen bounds changes no pixel") {
  test::ValidationGuard guard;
  {
    DenseModel model = test::make_test_face(20, 24);
    model.sparse =
        two_markers({0, -45, 60}, {95, 20, 40});           // B off the face: its dot joins the shape's bounds
    const std::vector<float> alpha = {3.0f, -3.0f, 3.0f};  // far out: the bounds must still hold
    const BlendReach reach =
        blend_reach({model.mean.positions.data(), size_t(model.mean.positions.size())},
                    {model.position_modes.data(), size_t(model.position_modes.size())}, 3);
    for (const char* view : {"front", "three-quarter", "profile"})
      for (const int msaa : {1, 4}) {
        CAPTURE(view);
        CAPTURE(msaa);
        HeadlessOptions options = test::test_render_options(160, 90);
        options.camera.view = parse_camera_view(view);
        options.msaa = msaa;
        options.markers = true;
        options.wireframe = true;
        HeadlessRenderer clipped(model, options);
        options.face.clip_to_bounds = false;
        HeadlessRenderer whole(model, options);
        const FrameImages a = clipped.render(alpha), b = whole.render(alpha);
        CHECK(a.rgba == b.rgba);
        CHECK(a.normal == b.normal);
        CHECK(a.distance == b.distance);
        // Not trivially equal: the rectangle is a part of the frame, and every drawn pixel lies inside it.
        const VkRect2D r =
            screen_rect(reach.box(alpha), clipped.camera().view, clipped.camera().proj, {160, 90}, 0);
        CHECK(double(r.extent.width) * r.extent.height < 0.8 * 160 * 90);
        int outside = 0, drawn = 0;
        for (int y = 0; y < 90; ++y)
          for (int x = 0; x < 160; ++x) {
            if (b.rgba[4 * (y * 160 + x) + 3] == 0) continue;
            ++drawn;
            // 2 px of slack: the wireframe's lines are 1 px wide
            outside += x < r.offset.x - 2 || y < r.offset.y - 2 ||
                       x >= r.offset.x + int(r.extent.width) + 2 ||
                       y >= r.offset.y + int(r.extent.height) + 2;
          }
        CHECK(drawn > 500);
        CHECK(outside <= 60);  // only the off-face marker dot (6 px) lies outside the shape's rectangle
      }
  }
  guard.check();
}

TEST_CASE("screen rectangle of a box: inside the target, whole target behind the camera, empty off screen") {
  const glm::mat4 view = glm::lookAt(glm::vec3(0, 0, 500), glm::vec3(0), glm::vec3(0, 1, 0));
  const glm::mat4 proj = glm::perspective(glm::radians(30.0f), 2.0f, 10.0f, 2000.0f);
  const VkExtent2D extent{200, 100};
  const VkRect2D centre = screen_rect({glm::vec3(-20), glm::vec3(20)}, view, proj, extent, 1);
  CHECK(centre.offset.x > 50);
  CHECK(centre.offset.x + int(centre.extent.width) < 150);
  CHECK(centre.offset.y > 0);
  CHECK(centre.offset.y + int(centre.extent.height) < 100);
  // Symmetric box on the optical axis: a centred rectangle.
  CHECK(std::abs(centre.offset.x + int(centre.extent.width) / 2 - 100) <= 1);
  const VkRect2D behind =
      screen_rect({glm::vec3(-20, -20, 450), glm::vec3(20, 20, 600)}, view, proj, extent, 1);
  CHECK(behind.extent.width == 200);
  CHECK(behind.extent.height == 100);
  const VkRect2D away =
      screen_rect({glm::vec3(900, -20, -20), glm::vec3(940, 20, 20)}, view, proj, extent, 1);
  CHECK(away.extent.width * away.extent.height == 0);
  // NaN coefficients: an unbounded box, so the whole target.
  BlendReach reach;
  reach.mean = {glm::vec3(-1), glm::vec3(1)};
  reach.modes = {{glm::vec3(-1), glm::vec3(1)}};
  const std::vector<float> nan_alpha = {std::nanf("")};
  const VkRect2D all = screen_rect(reach.box(nan_alpha), view, proj, extent, 1);
  CHECK(all.extent.width == 200);
}

TEST_CASE("validation catches a leaked Vulkan object so the zero-message checks can fail") {
  const ValidationCounts before = validation_totals();
  {
    GpuContext ctx(test::test_gpu_options());
    auto info = vk_info<VkFenceCreateInfo>(VK_STRUCTURE_TYPE_FENCE_CREATE_INFO);
    VkFence fence = VK_NULL_HANDLE;
    VK_CHECK(vkCreateFence(ctx.device(), &info, nullptr, &fence));
    // not destroyed: vkDestroyDevice must report it
  }
  const ValidationCounts after = validation_totals();
  CHECK(after.errors + after.warnings > before.errors + before.warnings);
}

TEST_CASE("VK_CHECK names the call and the place and the VkResult") {
  try {
    VK_CHECK(VK_ERROR_OUT_OF_DEVICE_MEMORY);
    FAIL("no throw");
  } catch (const VulkanError& e) {
    const std::string what = e.what();
    CHECK(what.find("VK_ERROR_OUT_OF_DEVICE_MEMORY") != std::string::npos);
    CHECK(what.find("render_test.cpp:") != std::string::npos);
    CHECK(e.result() == VK_ERROR_OUT_OF_DEVICE_MEMORY);
  }
}
