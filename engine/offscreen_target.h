// OffscreenTarget: the headless RenderTarget. Colour RGBA16F (linear), camera-space normal RGBA16F and
// camera distance R32F, multisampled (with a resolve) when samples > 1, plus D32 depth; end_frame copies
// the resolved images into host-visible buffers that read() converts into a FrameImages.
#pragma once

#include <cstdint>
#include <vector>

#include "gpu_resources.h"
#include "render_target.h"

namespace dh {

class GpuContext;

// One rendered frame on the host, rows top to bottom.
struct FrameImages {
  int width = 0, height = 0;
  std::vector<float> rgba;      // 4·W·H, linear; A = coverage (0 background, 1 face)
  std::vector<float> normal;    // 3·W·H, unit normal in camera space (x right, y up, z towards the camera);
                                // 0 on the background; averaged over samples on silhouette pixels
  std::vector<float> distance;  // W·H, Euclidean distance camera centre -> surface (mm); +inf background
                                // (and on pixels not fully covered, since resolve averages with +inf)
};

class OffscreenTarget final : public RenderTarget {
 public:
  OffscreenTarget(const GpuContext& ctx, uint32_t width, uint32_t height, VkSampleCountFlagBits samples);

  VkExtent2D extent() const override { return {width_, height_}; }
  VkSampleCountFlagBits samples() const override { return samples_; }
  std::array<VkFormat, 3> color_formats() const override;
  VkFormat depth_format() const override;
  FrameAttachments begin_frame(VkCommandBuffer cmd) override;
  void end_frame(VkCommandBuffer cmd) override;

  // false: end_frame leaves the images on the GPU (benchmarks of the render alone).
  void set_readback(bool readback) { readback_ = readback; }
  // The last frame; valid after the command buffer that recorded end_frame (with readback) completed.
  FrameImages read() const;

 private:
  uint32_t width_, height_;
  VkSampleCountFlagBits samples_;
  bool readback_ = true;
  std::array<GpuImage, 3> msaa_;      // empty when samples_ == 1
  std::array<GpuImage, 3> resolved_;  // single-sampled outputs
  GpuImage depth_;
  std::array<GpuBuffer, 3> host_;     // readback buffers, tightly packed rows
};

}  // namespace dh
