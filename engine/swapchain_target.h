// SwapchainTarget: the windowed RenderTarget. A VK_KHR_swapchain on the context's surface (the caller's
// window: the engine knows no window system), an sRGB colour format (the face pass writes linear colour,
// the hardware encodes), MSAA with a resolve into the swapchain image when samples > 1, D32 depth.
//
// Per frame (driven by FrameLoop): acquire → begin_frame (image to COLOR_ATTACHMENT, background outside the
// face's rectangle) → face pass → finish_face_pass → overlay pass onto overlay_view() → end_frame
// (→ PRESENT_SRC, after an optional copy for a screenshot) → present. With FXAA the face pass draws into an
// 8-bit sRGB image of the target's own, and finish_face_pass filters it into the swapchain image (FxaaPass),
// inside the face's rectangle. A resize or a minimised window makes the swapchain out of date: acquire() then
// returns false and the owner calls recreate() with the window's new size.
#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "fxaa_pass.h"
#include "gpu_resources.h"
#include "render_target.h"

namespace dh {

class GpuContext;

struct SwapchainOptions {
  bool vsync = true;  // FIFO; off: MAILBOX, else IMMEDIATE, else FIFO (the only mode every driver has)
  VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT;
  bool fxaa = false;  // post-process anti-aliasing (1 sample): the face pass renders offscreen, FXAA writes the image
  VkClearColorValue background{{0.045f, 0.05f, 0.06f, 1.0f}};  // linear
};

class SwapchainTarget final : public RenderTarget {
 public:
  // `wanted`: the window's framebuffer size in pixels (the surface's own extent wins when it has one).
  SwapchainTarget(const GpuContext& ctx, VkExtent2D wanted, const SwapchainOptions& options = {});
  ~SwapchainTarget() override;
  SwapchainTarget(const SwapchainTarget&) = delete;
  SwapchainTarget& operator=(const SwapchainTarget&) = delete;

  // Waits for the device, then builds the swapchain anew for the window's size. A zero size (minimised)
  // leaves no swapchain: usable() is false until a later recreate() with a real size.
  void recreate(VkExtent2D wanted);
  bool usable() const { return swapchain_ != VK_NULL_HANDLE; }
  // acquire() or present() found the surface changed (resized): recreate() before the next frame.
  bool out_of_date() const { return out_of_date_; }

  VkExtent2D extent() const override { return extent_; }
  VkSampleCountFlagBits samples() const override { return options_.samples; }
  std::array<VkFormat, 3> color_formats() const override;
  VkFormat depth_format() const override;
  VkClearColorValue clear_value(int output) const override;
  FrameAttachments begin_frame(VkCommandBuffer cmd, const VkRect2D& drawn) override;
  void finish_face_pass(VkCommandBuffer cmd) override;
  VkImageView overlay_view() const override { return images_.at(current_).view; }
  void end_frame(VkCommandBuffer cmd) override;

  bool presents() const override { return true; }
  bool acquire(VkSemaphore image_ready) override;
  VkSemaphore rendered_semaphore() const override { return images_.at(current_).rendered; }
  void present(VkQueue queue) override;

  // For an overlay pass with render passes of its own (Dear ImGui 1.86): the images' format and views;
  // generation() changes whenever recreate() replaced them.
  VkFormat format() const { return format_; }
  uint32_t image_count() const { return uint32_t(images_.size()); }
  VkImageView image_view(uint32_t i) const { return images_.at(i).view; }
  uint32_t current_image() const { return current_; }
  uint64_t generation() const { return generation_; }
  const std::string& present_mode_name() const { return present_mode_name_; }

  // Screenshot of what the window shows (overlay included): the next end_frame copies its image to host
  // memory; after that frame completed (FrameLoop::wait), read_screenshot() returns it as 8-bit sRGB RGB.
  void request_screenshot() { screenshot_requested_ = true; }
  bool screenshot_pending() const { return screenshot_recorded_ || screenshot_requested_; }
  Image read_screenshot();

 private:
  struct SwapImage {
    VkImage image = VK_NULL_HANDLE;  // owned by the swapchain
    VkImageView view = VK_NULL_HANDLE;
    VkSemaphore rendered = VK_NULL_HANDLE;  // signalled by the frame drawn into it, waited for by present
  };
  void choose_surface_format();
  void create_swapchain(VkExtent2D wanted);
  void create_images();
  void destroy_images();
  void destroy();

  const GpuContext& ctx_;
  SwapchainOptions options_;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  VkColorSpaceKHR color_space_ = VK_COLOR_SPACE_SRGB_NONLINEAR_KHR;
  VkPresentModeKHR present_mode_ = VK_PRESENT_MODE_FIFO_KHR;
  std::string present_mode_name_;
  bool copyable_ = false;  // the surface's images can be copy sources (screenshots)
  VkSwapchainKHR swapchain_ = VK_NULL_HANDLE;
  VkExtent2D extent_{0, 0};
  std::vector<SwapImage> images_;
  GpuImage msaa_, depth_;
  GpuImage scene_;                  // FXAA: the face pass's colour (8-bit sRGB), filtered into the swapchain image
  std::unique_ptr<FxaaPass> fxaa_;  // with options_.fxaa
  GpuBuffer screenshot_;  // host copy of one image, tightly packed rows
  VkRect2D drawn_{};  // this frame's face pass render area
  uint32_t current_ = 0;
  uint64_t generation_ = 0;
  bool out_of_date_ = false;
  bool screenshot_requested_ = false, screenshot_recorded_ = false;
};

}  // namespace dh
