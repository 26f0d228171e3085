// FxaaPass: one-sample post-process anti-aliasing (FXAA class: luma edge detection, edge orientation,
// search along the edge, sub-pixel blend; shaders/fxaa*.glsl) of the face pass's colour, as a cheap
// stand-in for MSAA where 4 samples cost too much (lavapipe shades and stores per sample).
//
// Input: the face pass's linear RGBA16F colour, premultiplied by coverage (A = coverage, background
// transparent black), or any sampled colour image of the same extent. Output: the anti-aliased image in
// the same convention (premultiplied; alpha filtered exactly like colour), into any colour-attachment
// format given at construction (RGBA16F, or an sRGB swapchain format, which encodes on store).
//
// Two full-screen draws in one dynamic-rendering pass: a gate copies every pixel and marks those with an
// edge in a D16 buffer of the pass's own; the filter runs behind an early depth test on the marks. A CPU
// device runs every branch of a shader for a whole block of pixels, so without the gate every pixel would
// pay for the edge search (3-4x the cost on lavapipe, measured with bench_render).
//
// What the caller does (the pass records barriers only for its own marks buffer):
//   before record(): `input` in VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, its writes made visible to
//     VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT / VK_ACCESS_2_SHADER_SAMPLED_READ_BIT;
//     `output` in VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, earlier accesses ordered before
//     VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT / VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT.
//   after record(): the layouts are unchanged; `output` was written at COLOR_ATTACHMENT_OUTPUT
//     (COLOR_ATTACHMENT_WRITE), `input` read at FRAGMENT_SHADER (SHADER_SAMPLED_READ), so the next write
//     of the input (the next frame's face pass) needs an execution dependency on FRAGMENT_SHADER.
//   Pixels of `output` outside `area` are not written (no load, no clear): clear them, or pass the whole
//   extent. With `area` = the face pass's render area nothing is lost: the pass changes only pixels with
//   a contrasting neighbour, and that area has a 2-pixel margin of background around the face.
//
// Input view: one descriptor set refers to it. update_input() rewrites it (and resizes the marks buffer)
// and may only be called while no submitted command buffer that uses this pass is pending (after
// vkDeviceWaitIdle, or after waiting for every frame in flight), e.g. after a resize recreated the image;
// record() checks that it is given the view and extent last set. Frames in flight may share one pass:
// record() orders its marks after the previous record()'s on the same queue.
#pragma once

#include <vulkan/vulkan.h>

#include "gpu_resources.h"

namespace dh {

class GpuContext;

// Thresholds in perceptual luma (sqrt of the linear luminance, ~0..1). Defaults: FXAA's "high quality"
// thresholds (they hardly matter for a face against a transparent background: its outline has far more
// contrast) and half its default sub-pixel strength.
struct FxaaOptions {
  // Smallest local contrast treated as an edge, as a fraction of the brightest luma around the pixel.
  float edge_threshold = 0.125f;
  // Smallest absolute local contrast treated as an edge (dark regions: leaves noise and gradients alone).
  float edge_threshold_min = 0.0625f;
  // Strength of the blend of one-pixel features, 0 (off) .. 1 (softest); the offset is at most this.
  // 0.5, not FXAA's 0.75: on staircase edges the term overrides the (more exact) edge offset, and at
  // 0.75 the polygon and face tests of tests/engine/fxaa_test.cpp end up ~8 % further from the truth.
  float subpixel = 0.5f;
};

class FxaaPass {
 public:
  FxaaPass(const GpuContext& ctx, VkFormat output_format, const FxaaOptions& options = {});
  ~FxaaPass();
  FxaaPass(const FxaaPass&) = delete;
  FxaaPass& operator=(const FxaaPass&) = delete;

  // Points the descriptor set at `input` (a sampled colour view of `extent` pixels) and sizes the marks
  // buffer; before the first record(), and see the header comment for when else.
  void update_input(VkImageView input, VkExtent2D extent);
  // Push constants, recorded by each record(): may change between frames.
  void set_options(const FxaaOptions& options) { options_ = options; }
  const FxaaOptions& options() const { return options_; }

  // Draws `output` (extent pixels, same extent as the input) inside `area` (clamped to the extent) with
  // dynamic rendering. `input` and `extent` must be those given to update_input (else dh::Error).
  void record(VkCommandBuffer cmd, VkImageView input, VkImageView output, VkExtent2D extent,
              const VkRect2D& area) const;

 private:
  void create_descriptors();
  void create_pipelines(VkFormat output_format);
  void destroy();
  const GpuContext& ctx_;
  FxaaOptions options_;
  VkImageView input_ = VK_NULL_HANDLE;
  VkSampler sampler_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline gate_pipeline_ = VK_NULL_HANDLE, filter_pipeline_ = VK_NULL_HANDLE;
  GpuImage marks_;  // D16, extent of the input: 0 where the gate found an edge, 1 elsewhere
};

}  // namespace dh
