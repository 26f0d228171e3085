// FaceRenderer: the graphics pass (shaders/face.*.glsl): the blended mesh with its texture, skin-like
// shading from a key and a fill light, depth test, MSAA (resolved by the target), and optional overlays
// (wireframe, sparse markers as dots). Records into any RenderTarget with dynamic rendering.
#pragma once

#include <vulkan/vulkan.h>

#include <span>

#include "common/mesh.h"
#include "gpu_resources.h"
#include "model_geometry.h"
#include "render_target.h"
#include "screen_bounds.h"
#include "shared_layout.h"

namespace dh {

class GpuContext;
class DenseBlender;

struct Lighting {
  glm::vec4 key_light{-0.45f, 0.55f, 0.70f, 0.95f};  // camera space direction towards light, intensity
  glm::vec4 fill_light{0.75f, 0.05f, 0.65f, 0.30f};
  float ambient = 0.10f;
  float specular = 0.10f;
  float shininess = 24.0f;
  float wrap = 0.35f;
};

struct Overlays {
  bool wireframe = false;
  std::span<const float> markers;  // 3N positions (mm); empty: none
  glm::vec3 color{0.05f, 0.35f, 0.9f};
  float marker_size_px = 6.0f;
};

// How the skin is coloured.
struct SurfaceStyle {
  bool textured = true;  // false: a plain skin tone (shape without the texture's detail)
  // Heat map of |DenseBlender::difference()| per vertex instead of the skin (0 blue … full scale red), mm.
  bool heat_map = false;
  float heat_full_scale_mm = 5.0f;
};

struct FaceRendererOptions {
  // Benchmarks only: shade the face with a flat colour (overlay.frag) to measure what rasterisation,
  // depth test, MSAA and resolve cost without the skin shading.
  bool flat_fragment = false;
  // Render area = the screen rectangle of the shape's bounds (screen_bounds.h) instead of the whole target:
  // the same image, at a fraction of the per-pixel cost on a CPU device. Benchmarks compare with false.
  bool clip_to_bounds = true;
};

class FaceRenderer {
 public:
  static constexpr int kMaxMarkers = 4096;  // vkCmdUpdateBuffer carries ≤ 64 KiB

  // `geometry` provides the surface attributes (UVs, albedo) and `texture` the skin's colour map, or a
  // plain skin tone when empty (positions and normals come from the blender every frame).
  FaceRenderer(const GpuContext& ctx, const RenderTarget& target, const ModelGeometry& geometry, const Image& texture,
               const FaceRendererOptions& options = {});
  ~FaceRenderer();
  FaceRenderer(const FaceRenderer&) = delete;
  FaceRenderer& operator=(const FaceRenderer&) = delete;

  // Records target.begin_frame and the face pass (the frame is finished by the caller: FrameLoop).
  // shape_bounds: a box (model coordinates) holding the blended shape of this frame (DenseBlender::bounds);
  // the overlays' markers are added to it here.
  void record(VkCommandBuffer cmd, RenderTarget& target, const DenseBlender& blender,
              const Box3& shape_bounds, const glm::mat4& view, const glm::mat4& proj,
              const Lighting& lighting = {}, const Overlays& overlays = {}, const SurfaceStyle& style = {}) const;
  // The render area record() uses for these bounds and overlays on `target`.
  VkRect2D render_area(const RenderTarget& target, const Box3& shape_bounds, const glm::mat4& view,
                       const glm::mat4& proj, const Overlays& overlays = {}) const;

  bool has_wireframe() const { return wire_pipeline_ != VK_NULL_HANDLE; }

 private:
  enum class PipelineKind { face, wire, marker };
  void upload_surface(const ModelGeometry& geometry, const Image& texture);
  void create_descriptor_set();
  VkPipeline create_pipeline(PipelineKind kind, const RenderTarget& target, bool flat_fragment) const;
  void destroy();
  const GpuContext& ctx_;
  bool clip_to_bounds_ = true;
  GpuBuffer surface_, frame_ubo_, markers_;
  GpuImage texture_;
  VkSampler sampler_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline face_pipeline_ = VK_NULL_HANDLE, wire_pipeline_ = VK_NULL_HANDLE, marker_pipeline_ = VK_NULL_HANDLE;
};

}  // namespace dh
