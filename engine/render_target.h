// RenderTarget: where the face pass draws. The headless path (OffscreenTarget: colour, normal and
// distance attachments read back to the host) and the windowed player (a swapchain target: colour only,
// then present) implement it; FaceRenderer records the same commands for either.
#pragma once

#include <vulkan/vulkan.h>

#include <array>
#include <limits>

#include "shared_layout.h"

namespace dh {

// One colour output of the face pass (indices DH_OUT_COLOR, DH_OUT_NORMAL, DH_OUT_DISTANCE).
struct ColorAttachment {
  VkImageView view = VK_NULL_HANDLE;          // rendered into (multisampled when samples > 1); NULL: dropped
  VkImageView resolve_view = VK_NULL_HANDLE;  // single-sampled result when samples > 1
};

struct FrameAttachments {
  std::array<ColorAttachment, 3> color;
  VkImageView depth = VK_NULL_HANDLE;
};

// What the face pass writes where nothing is drawn: transparent black, a zero normal, and an infinite
// camera distance (no surface).
inline VkClearColorValue face_pass_clear_value(int output) {
  VkClearColorValue v{};
  if (output == DH_OUT_DISTANCE) v.float32[0] = std::numeric_limits<float>::infinity();
  return v;
}

inline bool covers_extent(const VkRect2D& area, VkExtent2D extent) {
  return area.offset.x <= 0 && area.offset.y <= 0 &&
         int64_t(area.offset.x) + area.extent.width >= extent.width &&
         int64_t(area.offset.y) + area.extent.height >= extent.height;
}

class RenderTarget {
 public:
  virtual ~RenderTarget() = default;
  virtual VkExtent2D extent() const = 0;
  virtual VkSampleCountFlagBits samples() const = 0;
  // Format per face-pass output; VK_FORMAT_UNDEFINED for an output the target does not keep (a swapchain
  // keeps only DH_OUT_COLOR). Pipelines are built for exactly these formats.
  virtual std::array<VkFormat, 3> color_formats() const = 0;
  virtual VkFormat depth_format() const = 0;
  // Records the layout transitions into attachment layouts; returns the views for this frame. The face pass
  // will draw only inside `drawn` (its render area): the target gives every pixel outside it the clear
  // value (face_pass_clear_value) by then.
  virtual FrameAttachments begin_frame(VkCommandBuffer cmd, const VkRect2D& drawn) = 0;
  // Records what follows the pass: copies to host buffers here, a transition to PRESENT for a swapchain.
  virtual void end_frame(VkCommandBuffer cmd) = 0;
};

}  // namespace dh
