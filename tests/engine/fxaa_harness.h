// FxaaHarness: FxaaPass run on a host image, for the FXAA tests and bench_render. The host RGBA (4·W·H
// floats, premultiplied linear, rows top to bottom) is uploaded into an RGBA16F sampled image (the face
// pass's colour format), the pass draws an RGBA16F colour attachment of the same size, and run() reads
// it back. Everything waits (submit_and_wait): a test and benchmark tool, not a frame loop.
#pragma once

#include <glm/gtc/packing.hpp>

#include <cstdint>
#include <span>
#include <vector>

#include "fxaa_pass.h"
#include "gpu_context.h"
#include "gpu_resources.h"

namespace dh::test {

class FxaaHarness {
 public:
  static constexpr VkFormat kFormat = VK_FORMAT_R16G16B16A16_SFLOAT;

  FxaaHarness(const GpuContext& ctx, int width, int height, const FxaaOptions& options = {})
      : ctx_(ctx),
        extent_{uint32_t(width), uint32_t(height)},
        input_(ctx, {extent_.width, extent_.height, kFormat,
                     VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT}),
        output_(ctx, {extent_.width, extent_.height, kFormat,
                      VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT}),
        staging_(ctx, pixel_count() * 4 * sizeof(uint16_t),
                 VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, true),
        pass_(ctx, kFormat, options) {
    pass_.update_input(input_.view(), extent_);
  }

  FxaaPass& pass() { return pass_; }
  VkImageView input_view() const { return input_.view(); }
  VkExtent2D extent() const { return extent_; }

  // Fills the input image (left in SHADER_READ_ONLY_OPTIMAL, visible to fragment shaders).
  void upload(std::span<const float> rgba) {
    auto* halves = static_cast<uint16_t*>(staging_.mapped());
    for (size_t i = 0; i < pixel_count() * 4; ++i) halves[i] = glm::packHalf1x16(rgba[i]);
    ctx_.submit_and_wait([&](VkCommandBuffer cmd) {
      image_barrier(cmd, input_.image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                    VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, 0,
                    VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
      const VkBufferImageCopy region = whole_image();
      vkCmdCopyBufferToImage(cmd, staging_.buffer(), input_.image(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1,
                             &region);
      image_barrier(cmd, input_.image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                    VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                    VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                    VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    });
  }

  // The output's transition into COLOR_ATTACHMENT_OPTIMAL (after the previous readback's copy) and the
  // pass over `area` (default: the whole image): what a benchmark times.
  void record_pass(VkCommandBuffer cmd) const { record_pass(cmd, {{0, 0}, extent_}); }
  void record_pass(VkCommandBuffer cmd, const VkRect2D& area) const {
    image_barrier(cmd, output_.image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                  VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_TRANSFER_BIT, 0,
                  VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
    pass_.record(cmd, input_.view(), output_.view(), extent_, area);
  }

  // Uploads `rgba`, runs the pass over the whole image and returns its output (4·W·H floats).
  std::vector<float> run(std::span<const float> rgba) { return run(rgba, {{0, 0}, extent_}); }
  // Same over `area` only: the pixels outside it are undefined.
  std::vector<float> run(std::span<const float> rgba, const VkRect2D& area) {
    upload(rgba);
    ctx_.submit_and_wait([&](VkCommandBuffer cmd) {
      record_pass(cmd, area);
      image_barrier(cmd, output_.image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                    VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                    VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                    VK_ACCESS_2_TRANSFER_READ_BIT);
      const VkBufferImageCopy region = whole_image();
      vkCmdCopyImageToBuffer(cmd, output_.image(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, staging_.buffer(), 1,
                             &region);
      memory_barrier(cmd, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                     VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT);
    });
    const auto* halves = static_cast<const uint16_t*>(staging_.mapped());
    std::vector<float> out(pixel_count() * 4);
    for (size_t i = 0; i < out.size(); ++i) out[i] = glm::unpackHalf1x16(halves[i]);
    return out;
  }

 private:
  size_t pixel_count() const { return size_t(extent_.width) * extent_.height; }
  VkBufferImageCopy whole_image() const {
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {extent_.width, extent_.height, 1};
    return region;
  }

  const GpuContext& ctx_;
  VkExtent2D extent_;
  GpuImage input_, output_;
  GpuBuffer staging_;  // upload and readback, tightly packed RGBA16F rows
  FxaaPass pass_;
};

}  // namespace dh::test
