#include "dense_blender.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/error.h"
#include "embedded_shaders.h"
#include "gpu_context.h"
#include "shared_layout.h"
#include "vk_check.h"

namespace dh {

namespace {
uint32_t groups(int n, int size) { return static_cast<uint32_t>((n + size - 1) / size); }
constexpr VkBufferUsageFlags kStorage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
}  // namespace

BlendGeometry blend_geometry(const ModelGeometry& model) {
  BlendGeometry g;
  g.vertex_count = model.vertex_count;
  g.mode_count = model.mode_count;
  g.mean = model.mean;
  g.modes = model.modes;
  g.triangles = model.triangles;
  return g;
}

VertexFaceAdjacency vertex_face_adjacency(int vertex_count, std::span<const std::int32_t> triangles) {
  VertexFaceAdjacency adj;
  adj.offsets.assign(vertex_count + 1, 0);
  for (std::int32_t v : triangles) adj.offsets[v + 1]++;
  for (int v = 0; v < vertex_count; ++v) adj.offsets[v + 1] += adj.offsets[v];
  adj.faces.resize(triangles.size());
  std::vector<std::uint32_t> cursor(adj.offsets.begin(), adj.offsets.end() - 1);
  for (size_t i = 0; i < triangles.size(); ++i) adj.faces[cursor[triangles[i]]++] = static_cast<uint32_t>(i / 3);
  return adj;
}

DenseBlender::DenseBlender(const GpuContext& ctx, const BlendGeometry& g)
    : ctx_(ctx), vertex_count_(g.vertex_count), mode_count_(g.mode_count),
      triangle_count_(static_cast<int>(g.triangles.size() / 3)) {
  const size_t n3 = 3 * static_cast<size_t>(vertex_count_);
  if (vertex_count_ <= 0) throw Error("engine: the model has no vertices");
  if (g.mean.size() != n3) throw Error("engine: mean has " + std::to_string(g.mean.size()) + " floats, expected 3V");
  if (!g.modes.empty() && g.modes.size() != n3 * mode_count_)
    throw Error("engine: modes have " + std::to_string(g.modes.size()) + " floats, expected 3V·q");
  for (std::int32_t v : g.triangles)
    if (v < 0 || v >= vertex_count_) throw Error("engine: triangle index " + std::to_string(v) + " out of range");

  if (mode_count_ > DH_MAX_MODES)
    throw Error("engine: the model has " + std::to_string(mode_count_) + " modes, the blend shader takes at most " +
                std::to_string(DH_MAX_MODES));
  const size_t texels = gpu::blend_tile_count(vertex_count_) * DH_BLEND_TILE_FLOATS / 4 * std::max(mode_count_, 1);
  if (texels > ctx.properties().limits.maxTexelBufferElements)
    throw Error("engine: " + std::to_string(vertex_count_) + " vertices x " + std::to_string(mode_count_) +
                " modes need " + std::to_string(texels) + " texels, the device allows " +
                std::to_string(ctx.properties().limits.maxTexelBufferElements));

  try {
    upload_model(g);
    create_descriptor_sets();
    create_pipelines();
  } catch (...) {
    destroy();
    throw;
  }
}

// Mean, tiled modes, triangles and the vertex→face CSR on the device; the output buffers.
void DenseBlender::upload_model(const BlendGeometry& g) {
  const size_t n3 = 3 * static_cast<size_t>(vertex_count_);
  const size_t texels = gpu::blend_tile_count(vertex_count_) * DH_BLEND_TILE_FLOATS / 4 * std::max(mode_count_, 1);
  reach_ = blend_reach(g.mean, g.modes, mode_count_);
  if (g.modes.empty())  // benchmarks: every component of every mode is synthetic_mode_value
    reach_.modes.assign(mode_count_,
                        {glm::vec3(g.synthetic_mode_value), glm::vec3(g.synthetic_mode_value)});
  // Mean, zero padded to whole vec4s.
  const size_t n4 = vec4_count();
  std::vector<float> mean(4 * n4, 0.0f);
  std::copy(g.mean.begin(), g.mean.end(), mean.begin());
  mean_ = upload_buffer(ctx_, std::span<const float>(mean), kStorage);
  // Modes, tiled (shared_layout.h): ((t·q + k)·T + e] = Δ_k[t·T + e].
  const VkBufferUsageFlags mode_usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT;
  if (!g.modes.empty()) {
    std::vector<float> tiled(texels * 4, 0.0f);
    for (int k = 0; k < mode_count_; ++k)
      for (size_t i = 0; i < n3; ++i) tiled[gpu::blend_tiled_index(i, k, mode_count_)] = g.modes[k * n3 + i];
    modes_ = upload_buffer(ctx_, std::span<const float>(tiled), mode_usage);
  } else {  // benchmarks: a constant (any layout)
    modes_ = GpuBuffer(ctx_, texels * 16, mode_usage | VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false);
    uint32_t bits;
    std::memcpy(&bits, &g.synthetic_mode_value, 4);
    ctx_.submit_and_wait([&](VkCommandBuffer cmd) { vkCmdFillBuffer(cmd, modes_.buffer(), 0, VK_WHOLE_SIZE, bits); });
  }
  coeffs_ = GpuBuffer(ctx_, DH_MAX_MODES * sizeof(float),
                      VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
  const VkBufferUsageFlags vertex_out = kStorage | VK_BUFFER_USAGE_VERTEX_BUFFER_BIT |
                                        VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  positions_ = GpuBuffer(ctx_, n4 * 4 * sizeof(float), vertex_out, false);  // the blend writes whole vec4s
  difference_ = GpuBuffer(ctx_, n4 * 4 * sizeof(float), vertex_out, false);
  ctx_.submit_and_wait([&](VkCommandBuffer cmd) { vkCmdFillBuffer(cmd, difference_.buffer(), 0, VK_WHOLE_SIZE, 0); });
  normals_ = GpuBuffer(ctx_, n3 * sizeof(float), vertex_out, false);
  triangles_ = upload_buffer(ctx_, g.triangles, kStorage | VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
  face_normals_ = GpuBuffer(ctx_, std::max<VkDeviceSize>(4, g.triangles.size() * sizeof(float)), kStorage, false);
  const VertexFaceAdjacency adj = vertex_face_adjacency(vertex_count_, g.triangles);
  adj_offsets_ = upload_buffer(ctx_, std::span<const uint32_t>(adj.offsets), kStorage);
  adj_faces_ = upload_buffer(ctx_, std::span<const uint32_t>(adj.faces), kStorage);

}

void DenseBlender::create_descriptor_sets() {
  const VkDevice dev = ctx_.device();
  auto view_info = vk_info<VkBufferViewCreateInfo>(VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO);
  view_info.buffer = modes_.buffer();
  view_info.format = VK_FORMAT_R32G32B32A32_SFLOAT;  // uniform texel buffer support is mandatory for it
  view_info.offset = 0;
  view_info.range = VK_WHOLE_SIZE;
  VK_CHECK(vkCreateBufferView(dev, &view_info, nullptr, &modes_view_));

  const uint32_t bindings[] = {DH_BIND_MEAN,         DH_BIND_MODES,       DH_BIND_COEFFS,
                               DH_BIND_POSITIONS,    DH_BIND_TRIANGLES,   DH_BIND_FACE_NORMALS,
                               DH_BIND_ADJ_OFFSETS,  DH_BIND_ADJ_FACES,   DH_BIND_NORMALS};
  const GpuBuffer* buffers[] = {&mean_,         &modes_,        &coeffs_,      &positions_, &triangles_,
                                &face_normals_, &adj_offsets_, &adj_faces_,   &normals_};
  auto type_of = [](uint32_t binding) {
    return binding == DH_BIND_MODES    ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER
           : binding == DH_BIND_COEFFS ? VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER
                                       : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  };
  constexpr int kBindings = 9;
  VkDescriptorSetLayoutBinding layout_bindings[kBindings];
  for (int i = 0; i < kBindings; ++i)
    layout_bindings[i] = {bindings[i], type_of(bindings[i]), 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  // Two sets: the blend into positions_ (set_) and the difference blend into difference_ (difference_set_).
  const DescriptorSets sets = dh::create_descriptor_sets(dev, layout_bindings, 2);
  set_layout_ = sets.layout;
  pool_ = sets.pool;
  set_ = sets.sets[0];
  difference_set_ = sets.sets[1];
  for (VkDescriptorSet set : sets.sets) {
    VkDescriptorBufferInfo infos[kBindings];
    VkWriteDescriptorSet writes[kBindings];
    for (int i = 0; i < kBindings; ++i) {
      const GpuBuffer& buffer = bindings[i] == DH_BIND_POSITIONS && set == difference_set_ ? difference_ : *buffers[i];
      infos[i] = {buffer.buffer(), 0, VK_WHOLE_SIZE};
      writes[i] = vk_info<VkWriteDescriptorSet>(VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET);
      writes[i].dstSet = set;
      writes[i].dstBinding = bindings[i];
      writes[i].descriptorCount = 1;
      writes[i].descriptorType = type_of(bindings[i]);
      if (bindings[i] == DH_BIND_MODES)
        writes[i].pTexelBufferView = &modes_view_;
      else
        writes[i].pBufferInfo = &infos[i];
    }
    vkUpdateDescriptorSets(dev, kBindings, writes, 0, nullptr);
  }
}

void DenseBlender::create_pipelines() {
  const VkDevice dev = ctx_.device();
  VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(gpu::BlendPush)};
  static_assert(sizeof(gpu::BlendPush) == sizeof(gpu::NormalsPush));
  auto layout_info = vk_info<VkPipelineLayoutCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO);
  layout_info.setLayoutCount = 1;
  layout_info.pSetLayouts = &set_layout_;
  layout_info.pushConstantRangeCount = 1;
  layout_info.pPushConstantRanges = &push;
  VK_CHECK(vkCreatePipelineLayout(dev, &layout_info, nullptr, &layout_));

  auto make = [&](std::span<const uint32_t> spirv) {
    VkShaderModule module = create_shader_module(dev, spirv);
    auto info = vk_info<VkComputePipelineCreateInfo>(VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO);
    info.stage = vk_info<VkPipelineShaderStageCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO);
    info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    info.stage.module = module;
    info.stage.pName = "main";
    info.layout = layout_;
    VkPipeline pipeline = VK_NULL_HANDLE;
    const VkResult r = vkCreateComputePipelines(dev, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline);
    vkDestroyShaderModule(dev, module, nullptr);
    VK_CHECK(r);
    return pipeline;
  };
  blend_ = make(shaders::blend_comp());
  face_normals_pipeline_ = make(shaders::face_normals_comp());
  vertex_normals_ = make(shaders::vertex_normals_comp());
}

DenseBlender::~DenseBlender() { destroy(); }

void DenseBlender::destroy() {
  const VkDevice dev = ctx_.device();
  if (vertex_normals_) vkDestroyPipeline(dev, vertex_normals_, nullptr);
  if (face_normals_pipeline_) vkDestroyPipeline(dev, face_normals_pipeline_, nullptr);
  if (blend_) vkDestroyPipeline(dev, blend_, nullptr);
  if (layout_) vkDestroyPipelineLayout(dev, layout_, nullptr);
  if (pool_) vkDestroyDescriptorPool(dev, pool_, nullptr);  // frees set_
  if (set_layout_) vkDestroyDescriptorSetLayout(dev, set_layout_, nullptr);
  if (modes_view_) vkDestroyBufferView(dev, modes_view_, nullptr);
  modes_view_ = VK_NULL_HANDLE;
  vertex_normals_ = face_normals_pipeline_ = blend_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE;
  set_layout_ = VK_NULL_HANDLE;
  // GpuBuffer members release themselves (reverse declaration order) after this.
}

void DenseBlender::record_blend(VkCommandBuffer cmd, std::span<const float> alpha) const {
  record_sum(cmd, alpha, set_, true);
}

void DenseBlender::record_difference(VkCommandBuffer cmd, std::span<const float> alpha,
                                     std::span<const float> other) const {
  if (alpha.size() != other.size())
    throw Error("engine: a difference of " + std::to_string(alpha.size()) + " and " + std::to_string(other.size()) +
                " coefficients");
  std::vector<float> delta(alpha.size());
  for (size_t k = 0; k < alpha.size(); ++k) delta[k] = other[k] - alpha[k];
  record_sum(cmd, delta, difference_set_, false);
}

// Σ_k α_k Δ_k (+ mean) into the output buffer of `set` (eq. 3; without the mean: a difference of shapes).
void DenseBlender::record_sum(VkCommandBuffer cmd, std::span<const float> alpha, VkDescriptorSet set,
                              bool add_mean) const {
  if (static_cast<int>(alpha.size()) != mode_count_)
    throw Error("engine: got " + std::to_string(alpha.size()) + " coefficients for a model with " +
                std::to_string(mode_count_) + " modes");
  // The previous frame may still read coefficients / positions: order our writes after those reads.
  memory_barrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT |
                          VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                 0, VK_PIPELINE_STAGE_2_TRANSFER_BIT | VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, 0);
  if (mode_count_ > 0) {
    vkCmdUpdateBuffer(cmd, coeffs_.buffer(), 0, alpha.size_bytes(), alpha.data());
    memory_barrier(cmd, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                   VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_UNIFORM_READ_BIT);
  }
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, blend_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set, 0, nullptr);
  const gpu::BlendPush push{static_cast<uint32_t>(vertex_count_), static_cast<uint32_t>(mode_count_),
                            static_cast<uint32_t>(vec4_count()), add_mean ? 1u : 0u};
  vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
  const int invocations = static_cast<int>(gpu::blend_tile_count(vertex_count_)) * DH_BLEND_INVOCATIONS_PER_TILE;
  vkCmdDispatch(cmd, groups(invocations, DH_BLEND_WORKGROUP_SIZE), 1, 1);
  memory_barrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                 VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT |
                     VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                 VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT |
                     VK_ACCESS_2_TRANSFER_READ_BIT);
}

void DenseBlender::record_normals(VkCommandBuffer cmd) const {
  if (triangle_count_ == 0) return;
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set_, 0, nullptr);
  const gpu::NormalsPush push{static_cast<uint32_t>(vertex_count_), static_cast<uint32_t>(triangle_count_), 0, 0};
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, face_normals_pipeline_);
  vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
  vkCmdDispatch(cmd, groups(triangle_count_, DH_NORMALS_WORKGROUP_SIZE), 1, 1);
  memory_barrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                 VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_READ_BIT);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, vertex_normals_);
  vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
  vkCmdDispatch(cmd, groups(vertex_count_, DH_NORMALS_WORKGROUP_SIZE), 1, 1);
  memory_barrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                 VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT | VK_PIPELINE_STAGE_2_TRANSFER_BIT |
                     VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                 VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_2_TRANSFER_READ_BIT |
                     VK_ACCESS_2_SHADER_STORAGE_READ_BIT);
}

namespace {
std::vector<float> read_back(const GpuContext& ctx, const GpuBuffer& buffer, size_t floats) {
  GpuBuffer host(ctx, buffer.size(), VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  ctx.submit_and_wait([&](VkCommandBuffer cmd) {
    VkBufferCopy region{0, 0, buffer.size()};
    vkCmdCopyBuffer(cmd, buffer.buffer(), host.buffer(), 1, &region);
    memory_barrier(cmd, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                   VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT);
  });
  std::vector<float> out(floats);
  std::memcpy(out.data(), host.mapped(), out.size() * sizeof(float));
  return out;
}
}  // namespace

std::vector<float> DenseBlender::read_positions() const { return read_back(ctx_, positions_, 3 * size_t(vertex_count_)); }
std::vector<float> DenseBlender::read_normals() const { return read_back(ctx_, normals_, 3 * size_t(vertex_count_)); }

}  // namespace dh
