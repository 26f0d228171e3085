// DenseBlender: positions = mean + Σ_k α_k Δ_k (paper eq. 3) and area-weighted vertex normals, both on the
// GPU every frame. The modes are uploaded tiled and read as a uniform texel buffer, α is a uniform block
// (layout and why: shaders/shared_layout.h) (shaders/blend.comp.glsl, face_normals.comp.glsl, vertex_normals.comp.glsl). The model
// (mean, modes, triangles, vertex->face CSR) is uploaded once; per frame only the q coefficients travel,
// inside the command buffer (vkCmdUpdateBuffer), so no host buffer is shared between frames in flight.
// The output buffers are also the vertex buffers of the face pass.
#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <vector>

#include "common/dense_model.h"
#include "gpu_resources.h"
#include "model_geometry.h"
#include "screen_bounds.h"

namespace dh {

class GpuContext;

// Views of the model data the blender uploads (not owned).
struct BlendGeometry {
  int vertex_count = 0;
  int mode_count = 0;
  std::span<const float> mean;              // 3V, mm
  std::span<const float> modes;             // 3V·q, mode-major (column-major 3V × q; tiled on upload); empty: see below
  std::span<const std::int32_t> triangles;  // 3F
  // Benchmarks: when `modes` is empty, the modes buffer is filled on the GPU with this value instead of
  // uploading 3V·q floats from the host.
  float synthetic_mode_value = 0.01f;
};

BlendGeometry blend_geometry(const ModelGeometry& geometry);  // views into `geometry` (face and parts)

// CSR vertex -> incident faces: faces of vertex v are faces[offsets[v] .. offsets[v+1]).
struct VertexFaceAdjacency {
  std::vector<std::uint32_t> offsets;  // V + 1
  std::vector<std::uint32_t> faces;    // 3F
};
VertexFaceAdjacency vertex_face_adjacency(int vertex_count, std::span<const std::int32_t> triangles);

class DenseBlender {
 public:
  DenseBlender(const GpuContext& ctx, const BlendGeometry& geometry);
  ~DenseBlender();
  DenseBlender(const DenseBlender&) = delete;
  DenseBlender& operator=(const DenseBlender&) = delete;

  // Positions for α (alpha.size() must equal mode_count()), then the normals from the current positions,
  // the latter ending with a barrier that makes positions/normals visible to vertex input, compute and
  // transfer. The frame loop records both, with the face pass's set-up between them.
  void record_blend(VkCommandBuffer cmd, std::span<const float> alpha) const;
  void record_normals(VkCommandBuffer cmd) const;
  // difference() = Σ_k (other_k − alpha_k) Δ_k: per vertex, where `other`'s shape is relative to alpha's
  // (mm). The face pass colours a heat map by its length (the player's learner-vs-reference view).
  void record_difference(VkCommandBuffer cmd, std::span<const float> alpha, std::span<const float> other) const;

  // A box holding mean + Σ_k α_k Δ_k (model coordinates, mm): the face pass's render area comes from it.
  Box3 bounds(std::span<const float> alpha) const { return reach_.box(alpha); }

  int vertex_count() const { return vertex_count_; }
  int mode_count() const { return mode_count_; }
  int triangle_count() const { return triangle_count_; }
  const GpuBuffer& positions() const { return positions_; }  // float 3V, storage + vertex buffer
  const GpuBuffer& normals() const { return normals_; }      // float 3V, storage + vertex buffer
  const GpuBuffer& difference() const { return difference_; }  // float 3V (vec4 padded), zero until recorded
  const GpuBuffer& modes() const { return modes_; }  // tiled RGBA32F texels (shared_layout.h), zero padded
  size_t vec4_count() const { return (3 * size_t(vertex_count_) + 3) / 4; }
  const GpuBuffer& triangles() const { return triangles_; }  // uint 3F, storage + index buffer

  // Test/diagnostic readbacks (wait for the queue).
  std::vector<float> read_positions() const;
  std::vector<float> read_normals() const;

 private:
  const GpuContext& ctx_;
  int vertex_count_ = 0, mode_count_ = 0, triangle_count_ = 0;
  BlendReach reach_;
  GpuBuffer mean_, modes_, coeffs_, positions_, difference_, triangles_, face_normals_, adj_offsets_, adj_faces_,
      normals_;
  VkBufferView modes_view_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE, difference_set_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline blend_ = VK_NULL_HANDLE, face_normals_pipeline_ = VK_NULL_HANDLE, vertex_normals_ = VK_NULL_HANDLE;
  void upload_model(const BlendGeometry& geometry);
  void create_descriptor_sets();
  void create_pipelines();
  void record_sum(VkCommandBuffer cmd, std::span<const float> alpha, VkDescriptorSet set, bool add_mean) const;
  void destroy();
};

}  // namespace dh
