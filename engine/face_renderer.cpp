#include "face_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "common/error.h"
#include "dense_blender.h"
#include "embedded_shaders.h"
#include "gpu_context.h"
#include "graphics_pipeline.h"
#include "vk_check.h"

namespace dh {

namespace {

// RGBA8 copy of the texture (any channel count), or a 1×1 skin tone when there is none.
Image rgba_texture(const Image& in) {
  Image out;
  if (in.empty() || in.channels < 1) {
    out = {1, 1, 4, {200, 160, 140, 255}};
    return out;
  }
  out.width = in.width;
  out.height = in.height;
  out.channels = 4;
  out.pixels.resize(size_t(in.width) * in.height * 4);
  for (size_t i = 0; i < size_t(in.width) * in.height; ++i) {
    const uint8_t* p = &in.pixels[i * in.channels];
    uint8_t* q = &out.pixels[i * 4];
    if (in.channels >= 3) {
      q[0] = p[0], q[1] = p[1], q[2] = p[2];
    } else {
      q[0] = q[1] = q[2] = p[0];
    }
    q[3] = in.channels == 4 ? p[3] : in.channels == 2 ? p[1] : 255;
  }
  return out;
}

}  // namespace

FaceRenderer::FaceRenderer(const GpuContext& ctx, const RenderTarget& target, const ModelGeometry& geometry,
                           const Image& texture, const FaceRendererOptions& options)
    : ctx_(ctx), clip_to_bounds_(options.clip_to_bounds) {
  try {
    upload_surface(geometry, texture);
    create_descriptor_set();
    // Pipelines for the target's formats (dynamic rendering: no render pass objects).
    VkPhysicalDeviceFeatures features;
    vkGetPhysicalDeviceFeatures(ctx.physical_device(), &features);
    face_pipeline_ = create_pipeline(PipelineKind::face, target, options.flat_fragment);
    if (features.fillModeNonSolid) wire_pipeline_ = create_pipeline(PipelineKind::wire, target, false);
    marker_pipeline_ = create_pipeline(PipelineKind::marker, target, false);
  } catch (...) {
    destroy();
    throw;
  }
}

// The surface attributes (UVs and albedo per vertex), the texture and the per-frame buffers.
void FaceRenderer::upload_surface(const ModelGeometry& geometry, const Image& texture) {
  surface_ = upload_buffer(ctx_, std::span<const float>(geometry.surface), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
  frame_ubo_ = GpuBuffer(ctx_, sizeof(gpu::FrameUniforms),
                         VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
  markers_ = GpuBuffer(ctx_, kMaxMarkers * 3 * sizeof(float),
                       VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);

  // Texture: staging copy into an sRGB image (sampling returns linear values).
  const Image tex = rgba_texture(texture);
  texture_ = GpuImage(ctx_, {uint32_t(tex.width), uint32_t(tex.height), VK_FORMAT_R8G8B8A8_SRGB,
                            VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT});
  {
    GpuBuffer staging(ctx_, tex.pixels.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
    std::memcpy(staging.mapped(), tex.pixels.data(), tex.pixels.size());
    ctx_.submit_and_wait([&](VkCommandBuffer cmd) {
      image_barrier(cmd, texture_.image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                    VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, 0,
                    VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
      VkBufferImageCopy region{};
      region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
      region.imageExtent = {uint32_t(tex.width), uint32_t(tex.height), 1};
      vkCmdCopyBufferToImage(cmd, staging.buffer(), texture_.image(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1,
                             &region);
      image_barrier(cmd, texture_.image(), VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                    VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                    VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                    VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    });
  }
}

void FaceRenderer::create_descriptor_set() {
  const VkDevice dev = ctx_.device();
  sampler_ = create_linear_clamp_sampler(dev);
  const VkDescriptorSetLayoutBinding bindings[] = {
      {DH_BIND_FRAME, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT,
       nullptr},
      {DH_BIND_TEXTURE, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr}};
  const DescriptorSets sets = create_descriptor_sets(dev, bindings, 1);
  set_layout_ = sets.layout;
  pool_ = sets.pool;
  set_ = sets.sets[0];
  VkDescriptorBufferInfo ubo_info{frame_ubo_.buffer(), 0, VK_WHOLE_SIZE};
  VkDescriptorImageInfo image_info{sampler_, texture_.view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  VkWriteDescriptorSet writes[2] = {vk_info<VkWriteDescriptorSet>(VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET),
                                    vk_info<VkWriteDescriptorSet>(VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET)};
  writes[0].dstSet = set_;
  writes[0].dstBinding = DH_BIND_FRAME;
  writes[0].descriptorCount = 1;
  writes[0].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
  writes[0].pBufferInfo = &ubo_info;
  writes[1].dstSet = set_;
  writes[1].dstBinding = DH_BIND_TEXTURE;
  writes[1].descriptorCount = 1;
  writes[1].descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
  writes[1].pImageInfo = &image_info;
  vkUpdateDescriptorSets(dev, 2, writes, 0, nullptr);

  auto layout_info = vk_info<VkPipelineLayoutCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO);
  layout_info.setLayoutCount = 1;
  layout_info.pSetLayouts = &set_layout_;
  VK_CHECK(vkCreatePipelineLayout(dev, &layout_info, nullptr, &layout_));

}

namespace {

// The vertex and fragment shaders of a pipeline (the caller destroys both modules).
struct PipelineShaders {
  VkShaderModule vert = VK_NULL_HANDLE, frag = VK_NULL_HANDLE;
};

PipelineShaders load_shaders(VkDevice dev, bool marker, bool wire, bool flat_fragment, bool data_channels) {
  PipelineShaders out;
  out.vert = create_shader_module(dev, marker ? shaders::marker_vert() : shaders::face_vert());
  try {
    out.frag = create_shader_module(dev, marker                            ? shaders::marker_frag()
                                         : wire || flat_fragment           ? shaders::overlay_frag()
                                         : data_channels                   ? shaders::face_frag()
                                                                           : shaders::face_color_frag());
  } catch (...) {
    vkDestroyShaderModule(dev, out.vert, nullptr);
    throw;
  }
  return out;
}

}  // namespace

// Face (filled, shaded), wire (lines over it, depth-biased, colour only) or marker (points) pipeline: the
// engine's common state (graphics_pipeline.h) with the fields the three kinds differ in.
VkPipeline FaceRenderer::create_pipeline(PipelineKind kind, const RenderTarget& target, bool flat_fragment) const {
  const VkDevice dev = ctx_.device();
  const std::array<VkFormat, 3> formats = target.color_formats();
  const bool marker = kind == PipelineKind::marker, wire = kind == PipelineKind::wire;
  const PipelineShaders shader = load_shaders(dev, marker, wire, flat_fragment, formats[DH_OUT_NORMAL] != VK_FORMAT_UNDEFINED);
  GraphicsPipelineState state(shader.vert, shader.frag);

  // Positions, normals, the surface attributes (UV + albedo, ModelGeometry::surface) and the heat map's
  // difference; the markers: positions only.
  const VkVertexInputBindingDescription vbind[] = {
      {0, 12, VK_VERTEX_INPUT_RATE_VERTEX},
      {1, 12, VK_VERTEX_INPUT_RATE_VERTEX},
      {2, ModelGeometry::kSurfaceFloats * sizeof(float), VK_VERTEX_INPUT_RATE_VERTEX},
      {3, 12, VK_VERTEX_INPUT_RATE_VERTEX}};
  const VkVertexInputAttributeDescription vattr[] = {{DH_LOC_POSITION, 0, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                     {DH_LOC_NORMAL, 1, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                     {DH_LOC_UV, 2, VK_FORMAT_R32G32_SFLOAT, 0},
                                                     {DH_LOC_DIFFERENCE, 3, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                     {DH_LOC_ALBEDO, 2, VK_FORMAT_R32G32B32A32_SFLOAT, 8}};
  state.vertex_input.vertexBindingDescriptionCount = marker ? 1 : 4;
  state.vertex_input.pVertexBindingDescriptions = vbind;
  state.vertex_input.vertexAttributeDescriptionCount = marker ? 1 : 5;
  state.vertex_input.pVertexAttributeDescriptions = vattr;
  if (marker) state.assembly.topology = VK_PRIMITIVE_TOPOLOGY_POINT_LIST;
  if (wire) state.raster.polygonMode = VK_POLYGON_MODE_LINE;
  // No culling (the default): the mesh is open, and its back faces (inside the lips) are shaded too.
  state.raster.frontFace =
      VK_FRONT_FACE_COUNTER_CLOCKWISE;  // as in the model (glTF): the y flip in proj keeps it
  if (wire) {  // pull the lines in front of the surface they lie on
    state.raster.depthBiasEnable = VK_TRUE;
    state.raster.depthBiasConstantFactor = -1.0f;
    state.raster.depthBiasSlopeFactor = -1.0f;
  }
  state.multisample.rasterizationSamples = target.samples();
  state.depth.depthTestEnable = VK_TRUE;
  state.depth.depthWriteEnable = kind == PipelineKind::face ? VK_TRUE : VK_FALSE;
  state.depth.depthCompareOp = kind == PipelineKind::face ? VK_COMPARE_OP_LESS : VK_COMPARE_OP_LESS_OR_EQUAL;
  state.set_color_formats({formats.begin(), formats.end()});
  for (size_t i = 0; i < formats.size(); ++i)  // overlays change the picture, not the data channels
    if (formats[i] == VK_FORMAT_UNDEFINED ||
        !((kind == PipelineKind::face && !flat_fragment) || i == size_t{DH_OUT_COLOR}))
      state.blend[i].colorWriteMask = 0;
  state.depth_format = target.depth_format();

  auto release_shaders = [&] {
    vkDestroyShaderModule(dev, shader.frag, nullptr);
    vkDestroyShaderModule(dev, shader.vert, nullptr);
  };
  VkPipeline pipeline = VK_NULL_HANDLE;
  try {
    pipeline = state.create(dev, layout_);
  } catch (...) {
    release_shaders();
    throw;
  }
  release_shaders();
  return pipeline;
}

FaceRenderer::~FaceRenderer() { destroy(); }

void FaceRenderer::destroy() {
  const VkDevice dev = ctx_.device();
  for (VkPipeline* p : {&marker_pipeline_, &wire_pipeline_, &face_pipeline_}) {
    if (*p) vkDestroyPipeline(dev, *p, nullptr);
    *p = VK_NULL_HANDLE;
  }
  if (layout_) vkDestroyPipelineLayout(dev, layout_, nullptr);
  if (pool_) vkDestroyDescriptorPool(dev, pool_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(dev, set_layout_, nullptr);
  if (sampler_) vkDestroySampler(dev, sampler_, nullptr);
  layout_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE;
  set_layout_ = VK_NULL_HANDLE;
  sampler_ = VK_NULL_HANDLE;
}

VkRect2D FaceRenderer::render_area(const RenderTarget& target, const Box3& shape_bounds,
                                   const glm::mat4& view, const glm::mat4& proj,
                                   const Overlays& overlays) const {
  const VkExtent2D extent = target.extent();
  if (!clip_to_bounds_) return {{0, 0}, extent};
  Box3 box = shape_bounds;
  const size_t markers = std::min<size_t>(overlays.markers.size() / 3, kMaxMarkers);
  for (size_t i = 0; i < markers; ++i)
    box.include({overlays.markers[3 * i], overlays.markers[3 * i + 1], overlays.markers[3 * i + 2]});
  // Pixels a primitive inside the box can touch beyond its projection: the MSAA footprint and line width
  // (1 px each side), and the marker dots' radius.
  const float pad = 2.0f + (markers > 0 ? 0.5f * overlays.marker_size_px : 0.0f);
  VkRect2D area = screen_rect(box, view, proj, extent, pad);
  if (area.extent.width == 0 || area.extent.height == 0) area = {{0, 0}, {1, 1}};  // nothing on screen
  return area;
}

void FaceRenderer::record(VkCommandBuffer cmd, RenderTarget& target, const DenseBlender& blender,
                          const Box3& shape_bounds, const glm::mat4& view, const glm::mat4& proj,
                          const Lighting& lighting, const Overlays& overlays, const SurfaceStyle& style) const {
  gpu::FrameUniforms frame{};
  frame.view = view;
  frame.proj = proj;
  frame.key_light = lighting.key_light;
  frame.fill_light = lighting.fill_light;
  frame.shading = {lighting.ambient, lighting.specular, lighting.shininess, lighting.wrap};
  frame.overlay_color = {overlays.color, overlays.marker_size_px};
  frame.surface = {style.textured ? 1.0f : 0.0f, style.heat_map ? 1.0f : 0.0f, std::max(style.heat_full_scale_mm, 1e-3f),
                   0.0f};
  const uint32_t marker_count = static_cast<uint32_t>(std::min<size_t>(overlays.markers.size() / 3, kMaxMarkers));

  // Per-frame data travels in the command buffer; order after the previous frame's reads.
  memory_barrier(cmd, VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT | VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT |
                          VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT,
                 0, VK_PIPELINE_STAGE_2_TRANSFER_BIT, 0);
  vkCmdUpdateBuffer(cmd, frame_ubo_.buffer(), 0, sizeof(frame), &frame);
  if (marker_count > 0) vkCmdUpdateBuffer(cmd, markers_.buffer(), 0, marker_count * 12, overlays.markers.data());
  memory_barrier(cmd, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                 VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT | VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT |
                     VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT,
                 VK_ACCESS_2_UNIFORM_READ_BIT | VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT);

  const VkRect2D area = render_area(target, shape_bounds, view, proj, overlays);
  const FrameAttachments att = target.begin_frame(cmd, area);
  const VkExtent2D extent = target.extent();
  const bool resolve = target.samples() > VK_SAMPLE_COUNT_1_BIT;
  VkRenderingAttachmentInfo color[3];
  for (int i = 0; i < 3; ++i) {
    color[i] = vk_info<VkRenderingAttachmentInfo>(VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO);
    color[i].imageView = att.color[i].view;
    color[i].imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    if (resolve && att.color[i].resolve_view != VK_NULL_HANDLE) {
      color[i].resolveMode = VK_RESOLVE_MODE_AVERAGE_BIT;
      color[i].resolveImageView = att.color[i].resolve_view;
      color[i].resolveImageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    }
    color[i].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    color[i].storeOp = resolve ? VK_ATTACHMENT_STORE_OP_DONT_CARE : VK_ATTACHMENT_STORE_OP_STORE;
    color[i].clearValue.color = target.clear_value(i);
  }
  auto depth = vk_info<VkRenderingAttachmentInfo>(VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO);
  depth.imageView = att.depth;
  depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
  depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  depth.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  depth.clearValue.depthStencil = {1.0f, 0};
  auto rendering = vk_info<VkRenderingInfo>(VK_STRUCTURE_TYPE_RENDERING_INFO);
  rendering.renderArea = area;
  rendering.layerCount = 1;
  rendering.colorAttachmentCount = 3;
  rendering.pColorAttachments = color;
  rendering.pDepthAttachment = &depth;
  vkCmdBeginRendering(cmd, &rendering);

  const VkViewport viewport{0.0f, 0.0f, float(extent.width), float(extent.height), 0.0f, 1.0f};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &area);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_, 0, 1, &set_, 0, nullptr);
  const VkBuffer vertex_buffers[] = {blender.positions().buffer(), blender.normals().buffer(), surface_.buffer(),
                                     blender.difference().buffer()};
  const VkDeviceSize offsets[] = {0, 0, 0, 0};
  vkCmdBindVertexBuffers(cmd, 0, 4, vertex_buffers, offsets);
  vkCmdBindIndexBuffer(cmd, blender.triangles().buffer(), 0, VK_INDEX_TYPE_UINT32);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, face_pipeline_);
  vkCmdDrawIndexed(cmd, 3 * uint32_t(blender.triangle_count()), 1, 0, 0, 0);
  if (overlays.wireframe && wire_pipeline_) {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, wire_pipeline_);
    vkCmdDrawIndexed(cmd, 3 * uint32_t(blender.triangle_count()), 1, 0, 0, 0);
  }
  if (marker_count > 0) {
    const VkBuffer marker_buffer = markers_.buffer();
    vkCmdBindVertexBuffers(cmd, 0, 1, &marker_buffer, offsets);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, marker_pipeline_);
    vkCmdDraw(cmd, marker_count, 1, 0, 0);
  }
  vkCmdEndRendering(cmd);
}

}  // namespace dh
