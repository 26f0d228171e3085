// Where on screen the face can be: a conservative pixel rectangle for the face pass's render area.
//
// On a CPU device (lavapipe) every pixel of the render area costs: the multisampled clears, the per-sample
// depth and colour writes and the MSAA resolve all scale with it, and a face framed with a margin covers
// about 40 % of a 16:9 frame. Every vertex of the blended shape X = X̄ + Σ_k α_k Δ_k (eq. 3) lies inside the
// mean's box plus Σ_k α_k·[lo_k, hi_k], [lo_k, hi_k] the box of mode k's displacements (per axis, the ends
// swapped when α_k < 0), so the projection of that box bounds every pixel the frame can touch; outside it
// the pass would only write the clear values.
#pragma once

#include <vulkan/vulkan.h>

#include <glm/glm.hpp>
#include <span>
#include <vector>

namespace dh {

struct Box3 {
  glm::vec3 lo{0.0f}, hi{0.0f};  // model coordinates, mm; empty when lo > hi
  void include(const glm::vec3& p) { lo = glm::min(lo, p), hi = glm::max(hi, p); }
  static Box3 empty() { return {glm::vec3(1e30f), glm::vec3(-1e30f)}; }
};

// Bounds of the blended shapes of a model: the mean's box and the box of each mode's vertex displacements.
struct BlendReach {
  Box3 mean;
  std::vector<Box3> modes;  // q: per axis, min and max over vertices of Δ_k,v (mm)
  // Box holding mean + Σ_k α_k Δ_k for these coefficients (q of them; NaN: unbounded).
  Box3 box(std::span<const float> alpha) const;
};

// mean: 3V floats; modes: 3V·q, mode-major (mode k at [k·3V, (k+1)·3V)).
BlendReach blend_reach(std::span<const float> mean, std::span<const float> modes, int mode_count);

// Smallest pixel rectangle of an extent.width × extent.height target holding the projection of `box` under
// clip = proj · view, grown by pad_px on every side (antialiased edges, marker dots) and clipped to the
// target; the whole target when part of the box lies behind the camera plane. An empty box gives an
// empty rectangle.
VkRect2D screen_rect(const Box3& box, const glm::mat4& view, const glm::mat4& proj, VkExtent2D extent,
                     float pad_px);

}  // namespace dh
