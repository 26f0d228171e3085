#include "offscreen_target.h"

#include <cstring>
#include <glm/gtc/packing.hpp>

#include "gpu_context.h"

namespace dh {

namespace {
constexpr VkFormat kFormats[3] = {GpuContext::kColorFormat, GpuContext::kNormalFormat, GpuContext::kDistanceFormat};
constexpr uint32_t kBytesPerPixel[3] = {8, 8, 4};
}  // namespace

OffscreenTarget::OffscreenTarget(const GpuContext& ctx, uint32_t width, uint32_t height,
                                 VkSampleCountFlagBits samples)
    : width_(width), height_(height), samples_(samples) {
  for (int i = 0; i < 3; ++i) {
    GpuImageInfo info{width, height, kFormats[i],
                      VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT};
    resolved_[i] = GpuImage(ctx, info);
    if (samples > VK_SAMPLE_COUNT_1_BIT) {
      info.usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT;
      info.samples = samples;
      msaa_[i] = GpuImage(ctx, info);
    }
    host_[i] = GpuBuffer(ctx, VkDeviceSize(width) * height * kBytesPerPixel[i], VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  }
  depth_ = GpuImage(ctx, {width, height, GpuContext::kDepthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                          samples, VK_IMAGE_ASPECT_DEPTH_BIT});
}

std::array<VkFormat, 3> OffscreenTarget::color_formats() const { return {kFormats[0], kFormats[1], kFormats[2]}; }
VkFormat OffscreenTarget::depth_format() const { return GpuContext::kDepthFormat; }

FrameAttachments OffscreenTarget::begin_frame(VkCommandBuffer cmd) {
  FrameAttachments out;
  // Contents are cleared every frame, so UNDEFINED -> attachment discards the old ones; the barrier also
  // orders this frame's writes after the previous frame's copies.
  for (int i = 0; i < 3; ++i) {
    image_barrier(cmd, resolved_[i].image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                  VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                  VK_PIPELINE_STAGE_2_TRANSFER_BIT | VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                  VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
    if (msaa_[i]) {
      image_barrier(cmd, msaa_[i].image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                    VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                    VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                    VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
      out.color[i] = {msaa_[i].view(), resolved_[i].view()};
    } else {
      out.color[i] = {resolved_[i].view(), VK_NULL_HANDLE};
    }
  }
  image_barrier(cmd, depth_.image(), VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT);
  out.depth = depth_.view();
  return out;
}

void OffscreenTarget::end_frame(VkCommandBuffer cmd) {
  if (!readback_) return;
  for (int i = 0; i < 3; ++i) {
    image_barrier(cmd, resolved_[i].image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                  VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                  VK_ACCESS_2_TRANSFER_READ_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {width_, height_, 1};
    vkCmdCopyImageToBuffer(cmd, resolved_[i].image(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, host_[i].buffer(), 1,
                           &region);
  }
  memory_barrier(cmd, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                 VK_ACCESS_2_HOST_READ_BIT);
}

FrameImages OffscreenTarget::read() const {
  FrameImages f;
  f.width = static_cast<int>(width_);
  f.height = static_cast<int>(height_);
  const size_t n = size_t(width_) * height_;
  f.rgba.resize(4 * n);
  f.normal.resize(3 * n);
  f.distance.resize(n);
  const auto* color = static_cast<const uint64_t*>(host_[0].mapped());
  const auto* normal = static_cast<const uint64_t*>(host_[1].mapped());
  for (size_t i = 0; i < n; ++i) {
    const glm::vec4 c = glm::unpackHalf4x16(color[i]);
    const glm::vec4 nn = glm::unpackHalf4x16(normal[i]);
    for (int k = 0; k < 4; ++k) f.rgba[4 * i + k] = c[k];
    for (int k = 0; k < 3; ++k) f.normal[3 * i + k] = nn[k];
  }
  std::memcpy(f.distance.data(), host_[2].mapped(), n * sizeof(float));
  return f;
}

}  // namespace dh
