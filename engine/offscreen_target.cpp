#include "offscreen_target.h"

#include <algorithm>
#include <cstring>
#include <glm/gtc/packing.hpp>

#include "gpu_context.h"
#include "vk_check.h"

namespace dh {

namespace {
constexpr VkFormat kFormats[3] = {GpuContext::kColorFormat, GpuContext::kNormalFormat, GpuContext::kDistanceFormat};
constexpr uint32_t kBytesPerPixel[3] = {8, 8, 4};
}  // namespace

OffscreenTarget::OffscreenTarget(const GpuContext& ctx, uint32_t width, uint32_t height,
                                 VkSampleCountFlagBits samples, bool data_channels, int readback_slots)
    : width_(width), height_(height), samples_(samples), data_channels_(data_channels) {
  host_.resize(std::max(1, readback_slots));
  for (int i = 0; i < (data_channels ? 3 : 1); ++i) {
    GpuImageInfo info{width, height, kFormats[i],
                      VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT};
    resolved_[i] = GpuImage(ctx, info);
    if (samples > VK_SAMPLE_COUNT_1_BIT) {
      info.usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT;
      info.samples = samples;
      msaa_[i] = GpuImage(ctx, info);
    }
    for (auto& slot : host_)
      slot[i] = GpuBuffer(ctx, VkDeviceSize(width) * height * kBytesPerPixel[i], VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  }
  depth_ = GpuImage(ctx, {width, height, GpuContext::kDepthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                          samples, VK_IMAGE_ASPECT_DEPTH_BIT});
}

std::array<VkFormat, 3> OffscreenTarget::color_formats() const {
  if (!data_channels_) return {kFormats[0], VK_FORMAT_UNDEFINED, VK_FORMAT_UNDEFINED};
  return {kFormats[0], kFormats[1], kFormats[2]};
}
VkFormat OffscreenTarget::depth_format() const { return GpuContext::kDepthFormat; }

FrameAttachments OffscreenTarget::begin_frame(VkCommandBuffer cmd, const VkRect2D& drawn) {
  FrameAttachments out;
  // Contents are cleared every frame, so UNDEFINED -> attachment discards the old ones; the barrier also
  // orders this frame's writes after the previous frame's copies.
  for (int i = 0; i < 3; ++i) {
    if (!resolved_[i]) continue;  // not kept: the view stays NULL, the pass drops the output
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
  discard_into_depth_attachment(cmd, depth_.image());
  out.depth = depth_.view();
  if (!covers_extent(drawn, extent())) {
    // The face pass draws (and resolves) only inside `drawn`: clear the single-sampled outputs everywhere.
    record_clear_outputs(cmd, {resolved_[0].view(), resolved_[1].view(), resolved_[2].view()}, extent(), *this);
  }
  return out;
}

void OffscreenTarget::end_frame(VkCommandBuffer cmd) {
  if (!readback_) return;
  for (int i = 0; i < 3; ++i) {
    if (!resolved_[i]) continue;
    image_barrier(cmd, resolved_[i].image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                  VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                  VK_ACCESS_2_TRANSFER_READ_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {width_, height_, 1};
    vkCmdCopyImageToBuffer(cmd, resolved_[i].image(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                           host_.at(slot_)[i].buffer(), 1, &region);
  }
  memory_barrier(cmd, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                 VK_ACCESS_2_HOST_READ_BIT);
}

FrameImages OffscreenTarget::read(int slot) const {
  const std::array<GpuBuffer, 3>& host = host_.at(slot);
  FrameImages f;
  f.width = static_cast<int>(width_);
  f.height = static_cast<int>(height_);
  const size_t n = size_t(width_) * height_;
  f.rgba.resize(4 * n);
  const auto* color = static_cast<const uint64_t*>(host[0].mapped());
  for (size_t i = 0; i < n; ++i) {
    const glm::vec4 c = glm::unpackHalf4x16(color[i]);
    for (int k = 0; k < 4; ++k) f.rgba[4 * i + k] = c[k];
  }
  if (!data_channels_) return f;
  f.normal.resize(3 * n);
  f.distance.resize(n);
  const auto* normal = static_cast<const uint64_t*>(host[1].mapped());
  for (size_t i = 0; i < n; ++i) {
    const glm::vec4 nn = glm::unpackHalf4x16(normal[i]);
    for (int k = 0; k < 3; ++k) f.normal[3 * i + k] = nn[k];
  }
  std::memcpy(f.distance.data(), host[2].mapped(), n * sizeof(float));
  return f;
}

}  // namespace dh
