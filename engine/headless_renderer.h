// HeadlessRenderer: the engine put together for offline rendering: a GpuContext, the DenseBlender, an
// OffscreenTarget and the FaceRenderer, with the camera framed on the model's mean. One call per frame:
// coefficients in, FrameImages out (or nothing, for benchmarks). A windowed player builds the same parts
// with its swapchain target instead of OffscreenTarget.
//
// Frames in flight: submit() records the frame into one of kFramesInFlight command buffers and returns
// without waiting, so the host can convert / write the previous frame (EXR, PNG) while the device renders
// this one; collect() waits for a frame and reads it back. The frames share the model buffers and the
// attachments (the barriers at the start of each frame order it after the previous one on the queue);
// only the host readback copies are per frame.
#pragma once

#include <array>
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
  // Also render the camera-space normal and the camera distance (EXR output). false: colour only, cheaper.
  bool data_channels = true;
  CameraOptions camera;
  bool wireframe = false;
  bool markers = false;  // draw the sparse markers when the model has a sparse model
  Lighting lighting;
  GpuContextOptions gpu;
  FaceRendererOptions face;  // benchmarks: flat fragment shader
  bool profile = false;      // timestamps around the phases of every frame (see FrameProfile)
};

// Device time of one frame's phases (ms), from timestamp queries; all zero without profiling.
struct FrameProfile {
  double blend_ms = 0;    // coefficient upload + blend compute
  double normals_ms = 0;  // face normals + vertex normal gather
  double render_ms = 0;   // the face pass: clears, raster, shading, MSAA resolve, + readback copies
};

class HeadlessRenderer {
 public:
  static constexpr int kFramesInFlight = 2;

  // `model` must outlive the renderer only during construction (its data is uploaded), except
  // model.sparse, kept (copied) for the marker overlay.
  HeadlessRenderer(const DenseModel& model, const HeadlessOptions& options);
  ~HeadlessRenderer();
  HeadlessRenderer(const HeadlessRenderer&) = delete;
  HeadlessRenderer& operator=(const HeadlessRenderer&) = delete;

  // Blends with alpha (q floats), renders and reads the frame back (waits).
  FrameImages render(std::span<const float> alpha);
  // Same without readback (measures the GPU work alone); waits for completion.
  void render_without_readback(std::span<const float> alpha);

  // Pipelined use: records and submits the frame into the next slot, waiting only for the frame that
  // last used that slot (kFramesInFlight frames ago); that frame must have been collected if it had a
  // readback. Returns the slot.
  int submit(std::span<const float> alpha, bool readback);
  // Waits for the frame in `slot`; returns its images (empty FrameImages when it had no readback).
  FrameImages collect(int slot);
  void wait_idle();
  // Phases of the last frame collected from `slot` (profile option).
  FrameProfile profile(int slot) const { return profiles_.at(slot); }
  // Host milliseconds spent recording + submitting the last submit() (excluding the wait for the slot).
  double last_record_ms() const { return last_record_ms_; }

  GpuContext& context() { return *context_; }
  const DenseBlender& blender() const { return *blender_; }
  const Camera& camera() const { return camera_; }
  VkSampleCountFlagBits samples() const { return target_->samples(); }

 private:
  struct Slot {
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    bool pending = false;   // submitted, not waited for
    bool readback = false;  // has host copies not collected yet
  };
  void record(VkCommandBuffer cmd, std::span<const float> alpha, int slot);
  void wait_slot(int slot);
  void destroy_frames();
  // Declaration order = creation order; destruction runs in reverse, the context last.
  std::unique_ptr<GpuContext> context_;
  std::unique_ptr<DenseBlender> blender_;
  std::unique_ptr<OffscreenTarget> target_;
  std::unique_ptr<FaceRenderer> renderer_;
  Camera camera_;
  HeadlessOptions options_;
  std::optional<SparseModel> sparse_;
  std::vector<float> marker_positions_;
  std::array<Slot, kFramesInFlight> slots_{};
  std::array<FrameProfile, kFramesInFlight> profiles_{};
  VkQueryPool queries_ = VK_NULL_HANDLE;  // 4 timestamps per slot
  int next_slot_ = 0;
  double last_record_ms_ = 0;
};

}  // namespace dh
