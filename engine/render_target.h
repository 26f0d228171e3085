// RenderTarget: where a frame is drawn. The headless path (OffscreenTarget: colour, normal and distance
// attachments read back to the host) and the windowed player (SwapchainTarget: colour only, then present)
// implement it; FaceRenderer records the same commands for either, and the FrameLoop drives both:
//
//   acquire → begin_frame → face pass → finish_face_pass → [overlay pass] → end_frame → submit → present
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

class RenderTarget;

// Clears each single-sampled output view (NULL: skipped) to target.clear_value(i) over the whole extent,
// with a pass of its own (a render-pass clear: on lavapipe a threaded per-tile fill, one sample per pixel),
// then orders the face pass's writes after it. For a face pass drawing only part of the target.
void record_clear_outputs(VkCommandBuffer cmd, const std::array<VkImageView, 3>& views, VkExtent2D extent,
                          const RenderTarget& target);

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
  // What the face pass writes where nothing is drawn (per output). A window clears to its background.
  virtual VkClearColorValue clear_value(int output) const { return face_pass_clear_value(output); }
  // Records what follows the face pass and precedes any overlay pass (a post-process into the presented
  // image). Afterwards overlay_view() is in COLOR_ATTACHMENT_OPTIMAL with the frame in it.
  virtual void finish_face_pass(VkCommandBuffer /*cmd*/) {}
  // The single-sampled colour image an overlay pass (the player's UI) draws onto; NULL: none.
  virtual VkImageView overlay_view() const { return VK_NULL_HANDLE; }
  // Records what follows the frame: copies to host buffers here, a transition to PRESENT for a swapchain.
  virtual void end_frame(VkCommandBuffer cmd) = 0;

  // Presentation (a swapchain): acquire() picks the image this frame draws into, signalling `image_ready`
  // when the presentation engine has released it; false: the target is out of date (resized), nothing
  // may be recorded for it until it is re-created. present() queues the image, after `rendered`.
  // An offscreen target presents nothing and waits for nothing.
  virtual bool presents() const { return false; }
  virtual bool acquire(VkSemaphore /*image_ready*/) { return true; }
  virtual VkSemaphore rendered_semaphore() const { return VK_NULL_HANDLE; }
  virtual void present(VkQueue /*queue*/) {}
};

}  // namespace dh
