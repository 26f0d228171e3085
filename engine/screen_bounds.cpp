#include "screen_bounds.h"

#include <algorithm>
#include <cmath>

namespace dh {

Box3 BlendReach::box(std::span<const float> alpha) const {
  Box3 out = mean;
  for (size_t k = 0; k < alpha.size() && k < modes.size(); ++k) {
    const glm::vec3 a = alpha[k] * modes[k].lo, b = alpha[k] * modes[k].hi;
    out.lo += glm::min(a, b), out.hi += glm::max(a, b);
  }
  const glm::vec3 extent = out.hi - out.lo;
  if (!std::isfinite(extent.x + extent.y + extent.z)) return {glm::vec3(-INFINITY), glm::vec3(INFINITY)};
  return out;
}

BlendReach blend_reach(std::span<const float> mean, std::span<const float> modes, int mode_count) {
  BlendReach r;
  r.mean = Box3::empty();
  const size_t n3 = mean.size() - mean.size() % 3;
  for (size_t i = 0; i < n3; i += 3) r.mean.include({mean[i], mean[i + 1], mean[i + 2]});
  const size_t q = static_cast<size_t>(std::max(mode_count, 0));
  r.modes.assign(q, Box3{});
  if (modes.size() < n3 * q || n3 == 0) return r;
  for (size_t k = 0; k < q; ++k) {
    const float* d = modes.data() + k * n3;
    r.modes[k] = Box3::empty();
    for (size_t i = 0; i < n3; i += 3) r.modes[k].include({d[i], d[i + 1], d[i + 2]});
  }
  return r;
}

VkRect2D screen_rect(const Box3& box, const glm::mat4& view, const glm::mat4& proj, VkExtent2D extent,
                     float pad_px) {
  const VkRect2D full{{0, 0}, extent};
  if (!(box.lo.x <= box.hi.x && box.lo.y <= box.hi.y && box.lo.z <= box.hi.z)) return {{0, 0}, {0, 0}};
  const glm::mat4 clip_from_model = proj * view;
  float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (int c = 0; c < 8; ++c) {
    const glm::vec3 p{c & 1 ? box.hi.x : box.lo.x, c & 2 ? box.hi.y : box.lo.y, c & 4 ? box.hi.z : box.lo.z};
    const glm::vec4 clip = clip_from_model * glm::vec4(p, 1.0f);
    // A corner at or behind the camera plane: its projection is unbounded (and the box's projection is not
    // the projection of its corners), so draw the whole target.
    if (!(clip.w > 1e-3f)) return full;
    // Vulkan: NDC x, y ∈ [-1, 1] map to pixels [0, width] × [0, height] (the viewport is the whole target).
    const float px = (clip.x / clip.w * 0.5f + 0.5f) * float(extent.width);
    const float py = (clip.y / clip.w * 0.5f + 0.5f) * float(extent.height);
    x0 = std::min(x0, px), x1 = std::max(x1, px), y0 = std::min(y0, py), y1 = std::max(y1, py);
  }
  auto clamp = [](float v, uint32_t hi) { return std::clamp(v, 0.0f, float(hi)); };
  const float left = clamp(std::floor(x0 - pad_px), extent.width),
              right = clamp(std::ceil(x1 + pad_px), extent.width);
  const float top = clamp(std::floor(y0 - pad_px), extent.height),
              bottom = clamp(std::ceil(y1 + pad_px), extent.height);
  if (!(right > left && bottom > top)) return {{0, 0}, {0, 0}};  // entirely off screen
  return {{int32_t(left), int32_t(top)}, {uint32_t(right - left), uint32_t(bottom - top)}};
}

}  // namespace dh
