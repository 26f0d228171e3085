#include "swapchain_target.h"

#include <vulkan/vk_enum_string_helper.h>

#include <algorithm>
#include <cstring>

#include "common/error.h"
#include "gpu_context.h"
#include "vk_check.h"

namespace dh {

namespace {

// The face pass's image under FXAA: 8-bit sRGB like the presented image (sampling returns linear values),
// half the bytes of RGBA16F per pixel written and read.
constexpr VkFormat kSceneFormat = VK_FORMAT_R8G8B8A8_SRGB;

template <class T, class F>
std::vector<T> enumerate(F&& query) {
  uint32_t count = 0;
  VK_CHECK(query(&count, nullptr));
  std::vector<T> items(count);
  VK_CHECK(query(&count, items.data()));
  items.resize(count);
  return items;
}

VkPresentModeKHR choose_present_mode(const std::vector<VkPresentModeKHR>& modes, bool vsync) {
  if (vsync) return VK_PRESENT_MODE_FIFO_KHR;
  for (VkPresentModeKHR wanted : {VK_PRESENT_MODE_MAILBOX_KHR, VK_PRESENT_MODE_IMMEDIATE_KHR})
    if (std::find(modes.begin(), modes.end(), wanted) != modes.end()) return wanted;
  return VK_PRESENT_MODE_FIFO_KHR;
}

}  // namespace

SwapchainTarget::SwapchainTarget(const GpuContext& ctx, VkExtent2D wanted, const SwapchainOptions& options)
    : ctx_(ctx), options_(options) {
  if (ctx.surface() == VK_NULL_HANDLE)
    throw Error("engine: a swapchain target needs a GpuContext made with a window surface (create_surface)");
  if (options.fxaa && options.samples != VK_SAMPLE_COUNT_1_BIT)
    throw Error("engine: FXAA and MSAA exclude each other (FXAA filters one sample per pixel)");
  try {
    choose_surface_format();
    if (options.fxaa) fxaa_ = std::make_unique<FxaaPass>(ctx, format_);
    recreate(wanted);
  } catch (...) {
    destroy();
    throw;
  }
}

SwapchainTarget::~SwapchainTarget() { destroy(); }

void SwapchainTarget::destroy() {
  vkDeviceWaitIdle(ctx_.device());
  destroy_images();
  if (swapchain_) vkDestroySwapchainKHR(ctx_.device(), swapchain_, nullptr);
  swapchain_ = VK_NULL_HANDLE;
}

// sRGB formats first: the face pass writes linear colour and the presentation engine expects sRGB.
void SwapchainTarget::choose_surface_format() {
  const VkPhysicalDevice gpu = ctx_.physical_device();
  const VkSurfaceKHR surface = ctx_.surface();
  const auto formats = enumerate<VkSurfaceFormatKHR>(
      [&](uint32_t* n, VkSurfaceFormatKHR* f) { return vkGetPhysicalDeviceSurfaceFormatsKHR(gpu, surface, n, f); });
  if (formats.empty()) throw Error("engine: the window surface offers no image format");
  VkSurfaceFormatKHR chosen = formats.front();
  for (VkFormat wanted : {VK_FORMAT_B8G8R8A8_SRGB, VK_FORMAT_R8G8B8A8_SRGB}) {
    auto it = std::find_if(formats.begin(), formats.end(), [&](const VkSurfaceFormatKHR& f) {
      return f.format == wanted && f.colorSpace == VK_COLOR_SPACE_SRGB_NONLINEAR_KHR;
    });
    if (it != formats.end()) {
      chosen = *it;
      break;
    }
  }
  format_ = chosen.format;
  color_space_ = chosen.colorSpace;
  const auto modes = enumerate<VkPresentModeKHR>([&](uint32_t* n, VkPresentModeKHR* m) {
    return vkGetPhysicalDeviceSurfacePresentModesKHR(gpu, surface, n, m);
  });
  present_mode_ = choose_present_mode(modes, options_.vsync);
  present_mode_name_ = string_VkPresentModeKHR(present_mode_);
}

std::array<VkFormat, 3> SwapchainTarget::color_formats() const {
  return {fxaa_ ? kSceneFormat : format_, VK_FORMAT_UNDEFINED, VK_FORMAT_UNDEFINED};
}

VkFormat SwapchainTarget::depth_format() const { return GpuContext::kDepthFormat; }

VkClearColorValue SwapchainTarget::clear_value(int output) const {
  return output == DH_OUT_COLOR ? options_.background : face_pass_clear_value(output);
}

void SwapchainTarget::recreate(VkExtent2D wanted) {
  vkDeviceWaitIdle(ctx_.device());
  out_of_date_ = false;
  create_swapchain(wanted);
  create_images();
  ++generation_;
}

void SwapchainTarget::create_swapchain(VkExtent2D wanted) {
  VkSurfaceCapabilitiesKHR caps;
  VK_CHECK(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(ctx_.physical_device(), ctx_.surface(), &caps));
  VkExtent2D extent = caps.currentExtent;
  if (extent.width == UINT32_MAX) {  // the surface takes the swapchain's size
    extent.width = std::clamp(wanted.width, caps.minImageExtent.width, caps.maxImageExtent.width);
    extent.height = std::clamp(wanted.height, caps.minImageExtent.height, caps.maxImageExtent.height);
  }
  VkSwapchainKHR old = swapchain_;
  swapchain_ = VK_NULL_HANDLE;
  destroy_images();  // views and per-image semaphores of the old images; the device is idle
  if (extent.width == 0 || extent.height == 0 || wanted.width == 0 || wanted.height == 0) {
    if (old) vkDestroySwapchainKHR(ctx_.device(), old, nullptr);
    extent_ = {0, 0};
    return;  // minimised: no images to draw into
  }
  // Screenshots read 8-bit RGBA/BGRA texels.
  const bool four_bytes = format_ == VK_FORMAT_B8G8R8A8_SRGB || format_ == VK_FORMAT_R8G8B8A8_SRGB ||
                          format_ == VK_FORMAT_B8G8R8A8_UNORM || format_ == VK_FORMAT_R8G8B8A8_UNORM;
  copyable_ = four_bytes && (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
  auto info = vk_info<VkSwapchainCreateInfoKHR>(VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR);
  info.surface = ctx_.surface();
  info.minImageCount = caps.maxImageCount ? std::min(caps.minImageCount + 1, caps.maxImageCount) : caps.minImageCount + 1;
  info.imageFormat = format_;
  info.imageColorSpace = color_space_;
  info.imageExtent = extent;
  info.imageArrayLayers = 1;
  info.imageUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | (copyable_ ? VK_IMAGE_USAGE_TRANSFER_SRC_BIT : 0);
  info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.preTransform = caps.currentTransform;
  info.compositeAlpha = (caps.supportedCompositeAlpha & VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR)
                            ? VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR
                            : VkCompositeAlphaFlagBitsKHR(caps.supportedCompositeAlpha & -caps.supportedCompositeAlpha);
  info.presentMode = present_mode_;
  info.clipped = VK_TRUE;
  info.oldSwapchain = old;
  const VkResult made = vkCreateSwapchainKHR(ctx_.device(), &info, nullptr, &swapchain_);
  if (old) vkDestroySwapchainKHR(ctx_.device(), old, nullptr);
  VK_CHECK(made);
  extent_ = extent;
}

void SwapchainTarget::create_images() {
  if (!swapchain_) return;
  const VkDevice dev = ctx_.device();
  const auto images = enumerate<VkImage>(
      [&](uint32_t* n, VkImage* i) { return vkGetSwapchainImagesKHR(dev, swapchain_, n, i); });
  auto semaphore_info = vk_info<VkSemaphoreCreateInfo>(VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO);
  for (VkImage image : images) {
    SwapImage& s = images_.emplace_back();
    s.image = image;
    auto view = vk_info<VkImageViewCreateInfo>(VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO);
    view.image = image;
    view.viewType = VK_IMAGE_VIEW_TYPE_2D;
    view.format = format_;
    view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    VK_CHECK(vkCreateImageView(dev, &view, nullptr, &s.view));
    VK_CHECK(vkCreateSemaphore(dev, &semaphore_info, nullptr, &s.rendered));
  }
  if (options_.samples > VK_SAMPLE_COUNT_1_BIT)
    msaa_ = GpuImage(ctx_, {extent_.width, extent_.height, format_,
                            VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT,
                            options_.samples});
  depth_ = GpuImage(ctx_, {extent_.width, extent_.height, GpuContext::kDepthFormat,
                           VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, options_.samples, VK_IMAGE_ASPECT_DEPTH_BIT});
  if (fxaa_) {
    scene_ = GpuImage(ctx_, {extent_.width, extent_.height, kSceneFormat,
                             VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT});
    fxaa_->update_input(scene_.view(), extent_);  // the device is idle (recreate)
  }
  if (copyable_)
    screenshot_ = GpuBuffer(ctx_, VkDeviceSize(extent_.width) * extent_.height * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                            true);
  current_ = 0;
}

// Everything but the swapchain itself (create_swapchain hands the old one to its successor).
void SwapchainTarget::destroy_images() {
  const VkDevice dev = ctx_.device();
  for (SwapImage& s : images_) {
    if (s.rendered) vkDestroySemaphore(dev, s.rendered, nullptr);
    if (s.view) vkDestroyImageView(dev, s.view, nullptr);
  }
  images_.clear();
  msaa_ = GpuImage();
  depth_ = GpuImage();
  scene_ = GpuImage();
  screenshot_ = GpuBuffer();
  screenshot_recorded_ = false;
}

bool SwapchainTarget::acquire(VkSemaphore image_ready) {
  if (!swapchain_ || out_of_date_) return false;
  const VkResult r = vkAcquireNextImageKHR(ctx_.device(), swapchain_, UINT64_MAX, image_ready, VK_NULL_HANDLE,
                                           &current_);
  if (r == VK_ERROR_OUT_OF_DATE_KHR) {
    out_of_date_ = true;
    return false;
  }
  if (r == VK_SUBOPTIMAL_KHR) out_of_date_ = true;  // usable now; recreate after this frame
  else VK_CHECK(r);
  return true;
}

FrameAttachments SwapchainTarget::begin_frame(VkCommandBuffer cmd, const VkRect2D& drawn) {
  const SwapImage& s = images_.at(current_);
  // UNDEFINED: last frame's contents are not needed. COLOR_ATTACHMENT_OUTPUT as the source stage chains
  // the transition after the acquire semaphore's wait (FrameLoop waits at that stage).
  image_barrier(cmd, s.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, 0,
                VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT);
  FrameAttachments out;
  if (scene_) {  // FXAA: the face pass draws into scene_; the previous frame's filter may still read it
    image_barrier(cmd, scene_.image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                  VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                  VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT | VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, 0,
                  VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT);
    out.color[DH_OUT_COLOR] = {scene_.view(), VK_NULL_HANDLE};
  } else if (msaa_) {
    image_barrier(cmd, msaa_.image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                  VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
    out.color[DH_OUT_COLOR] = {msaa_.view(), s.view};
  } else {
    out.color[DH_OUT_COLOR] = {s.view, VK_NULL_HANDLE};
  }
  discard_into_depth_attachment(cmd, depth_.image());
  out.depth = depth_.view();
  // Outside the face's rectangle: the background, in the image the face pass draws into and, with FXAA
  // (which then filters only that rectangle), in the presented image too.
  drawn_ = drawn;
  if (!covers_extent(drawn, extent_)) {
    record_clear_outputs(cmd, {scene_ ? scene_.view() : s.view, VK_NULL_HANDLE, VK_NULL_HANDLE}, extent_, *this);
    if (scene_) record_clear_outputs(cmd, {s.view, VK_NULL_HANDLE, VK_NULL_HANDLE}, extent_, *this);
  }
  return out;
}

// FXAA: scene_ → the swapchain image inside the face's rectangle (the filter copies where it finds no edge;
// the rectangle keeps a 2-pixel background margin around the face, so its outline is filtered whole).
void SwapchainTarget::finish_face_pass(VkCommandBuffer cmd) {
  if (!scene_) return;
  image_barrier(cmd, scene_.image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
  fxaa_->record(cmd, scene_.view(), images_.at(current_).view, extent_, drawn_);
}

void SwapchainTarget::end_frame(VkCommandBuffer cmd) {
  const SwapImage& s = images_.at(current_);
  VkImageLayout layout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  VkPipelineStageFlags2 stage = VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT;
  VkAccessFlags2 access = VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT;
  if (screenshot_requested_ && copyable_) {
    image_barrier(cmd, s.image, VK_IMAGE_ASPECT_COLOR_BIT, layout, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, stage, access,
                  VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {extent_.width, extent_.height, 1};
    vkCmdCopyImageToBuffer(cmd, s.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, screenshot_.buffer(), 1, &region);
    memory_barrier(cmd, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                   VK_ACCESS_2_HOST_READ_BIT);
    layout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    stage = VK_PIPELINE_STAGE_2_TRANSFER_BIT;
    access = 0;  // reads need no availability
    screenshot_requested_ = false;
    screenshot_recorded_ = true;
  }
  // Presentation reads the image after the semaphore signalled at submission's end: no destination stage.
  image_barrier(cmd, s.image, VK_IMAGE_ASPECT_COLOR_BIT, layout, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, stage, access,
                VK_PIPELINE_STAGE_2_NONE, 0);
}

void SwapchainTarget::present(VkQueue queue) {
  auto info = vk_info<VkPresentInfoKHR>(VK_STRUCTURE_TYPE_PRESENT_INFO_KHR);
  const SwapImage& s = images_.at(current_);
  info.waitSemaphoreCount = 1;
  info.pWaitSemaphores = &s.rendered;
  info.swapchainCount = 1;
  info.pSwapchains = &swapchain_;
  info.pImageIndices = &current_;
  const VkResult r = vkQueuePresentKHR(queue, &info);
  if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR) out_of_date_ = true;
  else VK_CHECK(r);
}

Image SwapchainTarget::read_screenshot() {
  if (!copyable_) throw Error("engine: this window's images cannot be copied (no TRANSFER_SRC usage): no screenshot");
  if (!screenshot_recorded_) throw Error("engine: read_screenshot() before a frame recorded the copy");
  screenshot_recorded_ = false;
  Image out;
  out.width = int(extent_.width);
  out.height = int(extent_.height);
  out.channels = 3;
  const size_t n = size_t(extent_.width) * extent_.height;
  out.pixels.resize(3 * n);
  const auto* bytes = static_cast<const uint8_t*>(screenshot_.mapped());
  const bool bgra = format_ == VK_FORMAT_B8G8R8A8_SRGB || format_ == VK_FORMAT_B8G8R8A8_UNORM;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) out.pixels[3 * i + size_t(c)] = bytes[4 * i + size_t(bgra ? 2 - c : c)];
  return out;
}

}  // namespace dh
