#include "fxaa_pass.h"

#include <algorithm>

#include "common/error.h"
#include "embedded_shaders.h"
#include "gpu_context.h"
#include "gpu_resources.h"
#include "graphics_pipeline.h"
#include "shared_layout.h"
#include "vk_check.h"

namespace dh {

namespace {

// `area` cut to the extent (render area and scissor must lie inside the attachment).
VkRect2D clamp_to_extent(const VkRect2D& area, VkExtent2D extent) {
  const int64_t x0 = std::clamp<int64_t>(area.offset.x, 0, extent.width);
  const int64_t y0 = std::clamp<int64_t>(area.offset.y, 0, extent.height);
  const int64_t x1 = std::clamp<int64_t>(int64_t(area.offset.x) + area.extent.width, x0, extent.width);
  const int64_t y1 = std::clamp<int64_t>(int64_t(area.offset.y) + area.extent.height, y0, extent.height);
  return {{int32_t(x0), int32_t(y0)}, {uint32_t(x1 - x0), uint32_t(y1 - y0)}};
}

// The pass's depth buffer holds the gate's marks (0: edge, 1: none); 16 bits hold both exactly.
constexpr VkFormat kMarksFormat = VK_FORMAT_D16_UNORM;

// A full-screen draw without vertices or blending into one colour attachment of `format` and the marks:
// the gate writes them (compare ALWAYS, its shader sets the depth), the filter tests its depth 0.5
// against them (GREATER: passes on edge marks only) without writing.
VkPipeline create_fullscreen_pipeline(VkDevice dev, VkPipelineLayout layout, VkFormat format,
                                      VkShaderModule vert, VkShaderModule frag, bool gate) {
  GraphicsPipelineState state(vert, frag);
  state.depth.depthTestEnable = VK_TRUE;
  state.depth.depthWriteEnable = gate ? VK_TRUE : VK_FALSE;
  state.depth.depthCompareOp = gate ? VK_COMPARE_OP_ALWAYS : VK_COMPARE_OP_GREATER;
  state.set_color_formats({format});
  state.depth_format = kMarksFormat;
  return state.create(dev, layout);
}

}  // namespace

FxaaPass::FxaaPass(const GpuContext& ctx, VkFormat output_format, const FxaaOptions& options)
    : ctx_(ctx), options_(options) {
  try {
    create_descriptors();
    create_pipelines(output_format);
  } catch (...) {
    destroy();
    throw;
  }
}

FxaaPass::~FxaaPass() { destroy(); }

void FxaaPass::destroy() {
  const VkDevice dev = ctx_.device();
  if (filter_pipeline_) vkDestroyPipeline(dev, filter_pipeline_, nullptr);
  if (gate_pipeline_) vkDestroyPipeline(dev, gate_pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(dev, layout_, nullptr);
  if (pool_) vkDestroyDescriptorPool(dev, pool_, nullptr);  // frees set_
  if (set_layout_) vkDestroyDescriptorSetLayout(dev, set_layout_, nullptr);
  if (sampler_) vkDestroySampler(dev, sampler_, nullptr);
  filter_pipeline_ = VK_NULL_HANDLE;
  gate_pipeline_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE;
  set_ = VK_NULL_HANDLE;
  set_layout_ = VK_NULL_HANDLE;
  sampler_ = VK_NULL_HANDLE;
}

// Linear clamp sampler (the edge search and the final fetch read between pixel centres; clamp: the image
// border repeats its last pixels), the one-binding set layout, its set and the pipeline layout.
void FxaaPass::create_descriptors() {
  const VkDevice dev = ctx_.device();
  sampler_ = create_linear_clamp_sampler(dev);
  const VkDescriptorSetLayoutBinding binding{DH_BIND_FXAA_INPUT, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1,
                                             VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
  const DescriptorSets sets = create_descriptor_sets(dev, {&binding, 1}, 1);
  set_layout_ = sets.layout;
  pool_ = sets.pool;
  set_ = sets.sets[0];

  const VkPushConstantRange push{VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(gpu::FxaaPush)};
  auto layout_info = vk_info<VkPipelineLayoutCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO);
  layout_info.setLayoutCount = 1;
  layout_info.pSetLayouts = &set_layout_;
  layout_info.pushConstantRangeCount = 1;
  layout_info.pPushConstantRanges = &push;
  VK_CHECK(vkCreatePipelineLayout(dev, &layout_info, nullptr, &layout_));
}

void FxaaPass::create_pipelines(VkFormat output_format) {
  const VkDevice dev = ctx_.device();
  VkShaderModule vert = create_shader_module(dev, shaders::fxaa_vert());
  VkShaderModule gate = VK_NULL_HANDLE, filter = VK_NULL_HANDLE;
  try {
    gate = create_shader_module(dev, shaders::fxaa_gate_frag());
    filter = create_shader_module(dev, shaders::fxaa_frag());
    gate_pipeline_ = create_fullscreen_pipeline(dev, layout_, output_format, vert, gate, true);
    filter_pipeline_ = create_fullscreen_pipeline(dev, layout_, output_format, vert, filter, false);
  } catch (...) {
    for (VkShaderModule m : {filter, gate, vert})
      if (m) vkDestroyShaderModule(dev, m, nullptr);
    throw;
  }
  for (VkShaderModule m : {filter, gate, vert}) vkDestroyShaderModule(dev, m, nullptr);
}

void FxaaPass::update_input(VkImageView input, VkExtent2D extent) {
  VkDescriptorImageInfo image_info{sampler_, input, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  auto write = vk_info<VkWriteDescriptorSet>(VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET);
  write.dstSet = set_;
  write.dstBinding = DH_BIND_FXAA_INPUT;
  write.descriptorCount = 1;
  write.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
  write.pImageInfo = &image_info;
  vkUpdateDescriptorSets(ctx_.device(), 1, &write, 0, nullptr);
  input_ = input;
  if (!marks_ || marks_.info().width != extent.width || marks_.info().height != extent.height)
    marks_ = GpuImage(ctx_, {extent.width, extent.height, kMarksFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                             VK_SAMPLE_COUNT_1_BIT, VK_IMAGE_ASPECT_DEPTH_BIT});
}

void FxaaPass::record(VkCommandBuffer cmd, VkImageView input, VkImageView output, VkExtent2D extent,
                      const VkRect2D& area) const {
  if (input == VK_NULL_HANDLE || input != input_)
    throw Error("FxaaPass::record: the input view is not the one given to update_input()");
  if (extent.width != marks_.info().width || extent.height != marks_.info().height)
    throw Error("FxaaPass::record: the extent is not the one given to update_input()");
  const VkRect2D drawn = clamp_to_extent(area, extent);
  if (drawn.extent.width == 0 || drawn.extent.height == 0) return;
  // The marks of the previous record() (same queue) are dead: only its depth tests must finish first.
  image_barrier(cmd, marks_.image(), VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);
  // The gate writes every pixel of the area (colour and mark): nothing to load, the marks not kept.
  auto attachment = [](VkImageView view, VkImageLayout layout, VkAttachmentStoreOp store) {
    auto a = vk_info<VkRenderingAttachmentInfo>(VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO);
    a.imageView = view;
    a.imageLayout = layout;
    a.loadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    a.storeOp = store;
    return a;
  };
  const auto color = attachment(output, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_ATTACHMENT_STORE_OP_STORE);
  const auto marks =
      attachment(marks_.view(), VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, VK_ATTACHMENT_STORE_OP_DONT_CARE);
  auto rendering = vk_info<VkRenderingInfo>(VK_STRUCTURE_TYPE_RENDERING_INFO);
  rendering.renderArea = drawn;
  rendering.layerCount = 1;
  rendering.colorAttachmentCount = 1;
  rendering.pColorAttachments = &color;
  rendering.pDepthAttachment = &marks;
  vkCmdBeginRendering(cmd, &rendering);

  // The viewport spans the whole extent so that gl_FragCoord is the pixel position in the input.
  const VkViewport viewport{0.0f, 0.0f, float(extent.width), float(extent.height), 0.0f, 1.0f};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &drawn);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_, 0, 1, &set_, 0, nullptr);
  gpu::FxaaPush push{};
  push.inv_width = 1.0f / float(extent.width);
  push.inv_height = 1.0f / float(extent.height);
  push.edge_threshold = options_.edge_threshold;
  push.edge_threshold_min = options_.edge_threshold_min;
  push.subpixel = options_.subpixel;
  vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof push, &push);
  // Same pixel, same render pass: the filter's depth test sees the gate's marks (primitive order).
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, gate_pipeline_);
  vkCmdDraw(cmd, 3, 1, 0, 0);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, filter_pipeline_);
  vkCmdDraw(cmd, 3, 1, 0, 0);
  vkCmdEndRendering(cmd);
}

}  // namespace dh
