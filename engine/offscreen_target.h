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
  // data_channels: also the normal and distance attachments (EXR); false: colour only (PNG, preview,
  // benchmarks), which drops two of the three multisampled attachments and their resolves.
  // readback_slots: independent host copies, one per frame in flight (see HeadlessRenderer).
  OffscreenTarget(const GpuContext& ctx, uint32_t width, uint32_t height, VkSampleCountFlagBits samples,
                  bool data_channels = true, int readback_slots = 1);

  VkExtent2D extent() const override { return {width_, height_}; }
  VkSampleCountFlagBits samples() const override { return samples_; }
  std::array<VkFormat, 3> color_formats() const override;
  VkFormat depth_format() const override;
  FrameAttachments begin_frame(VkCommandBuffer cmd, const VkRect2D& drawn) override;
  void end_frame(VkCommandBuffer cmd) override;

  // false: end_frame leaves the images on the GPU (benchmarks of the render alone).
  void set_readback(bool readback) { readback_ = readback; }
  // Host copy that the next end_frame writes (0 .. readback_slots - 1).
  void set_readback_slot(int slot) { slot_ = slot; }
  bool data_channels() const { return data_channels_; }
  // The frame copied into `slot`; valid after the command buffer that recorded its end_frame completed.
  // Without data channels, `normal` and `distance` stay empty.
  FrameImages read(int slot = 0) const;

 private:
  uint32_t width_, height_;
  VkSampleCountFlagBits samples_;
  bool data_channels_ = true;
  bool readback_ = true;
  int slot_ = 0;
  std::array<GpuImage, 3> msaa_;      // empty when samples_ == 1 (or the output is not kept)
  std::array<GpuImage, 3> resolved_;  // single-sampled outputs; empty when not kept
  GpuImage depth_;
  std::vector<std::array<GpuBuffer, 3>> host_;  // per slot: readback buffers, tightly packed rows
};

}  // namespace dh
