// HeadlessRenderer: the engine put together for offline rendering: a GpuContext, the DenseBlender, an
// OffscreenTarget and the FaceRenderer, with the camera framed on the model's mean. One call per frame:
// coefficients in, FrameImages out (or nothing, for benchmarks). A windowed player builds the same parts
// with its swapchain target instead of OffscreenTarget.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "camera.h"
#include "common/dense_model.h"
#include "dense_blender.h"
#include "face_renderer.h"
#include "gpu_context.h"
#include "offscreen_target.h"

namespace dh {

struct HeadlessOptions {
  int width = 1280;
  int height = 720;
  int msaa = 4;  // wanted samples; the highest supported count ≤ this is used
  CameraOptions camera;
  bool wireframe = false;
  bool markers = false;  // draw the sparse markers when the model has a sparse model
  Lighting lighting;
  GpuContextOptions gpu;
};

class HeadlessRenderer {
 public:
  // `model` must outlive the renderer only during construction (its data is uploaded), except
  // model.sparse, kept (copied) for the marker overlay.
  HeadlessRenderer(const DenseModel& model, const HeadlessOptions& options);

  // Blends with alpha (q floats), renders and reads the frame back.
  FrameImages render(std::span<const float> alpha);
  // Same without readback (measures the GPU work alone); waits for completion.
  void render_without_readback(std::span<const float> alpha);

  GpuContext& context() { return *context_; }
  const DenseBlender& blender() const { return *blender_; }
  const Camera& camera() const { return camera_; }
  VkSampleCountFlagBits samples() const { return target_->samples(); }

 private:
  void record(VkCommandBuffer cmd, std::span<const float> alpha);
  // Declaration order = creation order; destruction runs in reverse, the context last.
  std::unique_ptr<GpuContext> context_;
  std::unique_ptr<DenseBlender> blender_;
  std::unique_ptr<OffscreenTarget> target_;
  std::unique_ptr<FaceRenderer> renderer_;
  Camera camera_;
  HeadlessOptions options_;
  std::optional<SparseModel> sparse_;
  std::vector<float> marker_positions_;
};

}  // namespace dh
