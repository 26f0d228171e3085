// The fixed-function state of one graphics pipeline for dynamic rendering, with the defaults every pipeline
// of the engine shares: two shader stages (vertex, fragment; entry "main"), triangles, filled, no culling,
// one sample, one viewport and scissor set when recording, no blending. A caller changes the fields its
// pipeline differs in and creates it; the pointers between the structs are linked only then, so the state can
// be copied and changed freely before.
#pragma once

#include <vulkan/vulkan.h>

#include <vector>

namespace dh {

struct GraphicsPipelineState {
  GraphicsPipelineState(VkShaderModule vertex, VkShaderModule fragment);

  VkPipelineShaderStageCreateInfo stages[2];  // vertex, fragment
  VkPipelineVertexInputStateCreateInfo vertex_input;  // none: the shader makes its vertices
  VkPipelineInputAssemblyStateCreateInfo assembly;
  VkPipelineRasterizationStateCreateInfo raster;
  VkPipelineMultisampleStateCreateInfo multisample;
  VkPipelineDepthStencilStateCreateInfo depth;  // off
  // One format per colour attachment (VK_FORMAT_UNDEFINED: none there) and each one's blend state, which
  // writes every channel unless changed.
  std::vector<VkFormat> color_formats;
  std::vector<VkPipelineColorBlendAttachmentState> blend;
  VkFormat depth_format = VK_FORMAT_UNDEFINED;

  // The attachments: `formats`, each written in full.
  void set_color_formats(std::vector<VkFormat> formats);
  // Throws dh::Error (with Vulkan's result) where the driver refuses the pipeline.
  VkPipeline create(VkDevice device, VkPipelineLayout layout) const;
};

}  // namespace dh
