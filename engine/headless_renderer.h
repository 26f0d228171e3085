// HeadlessRenderer: the engine put together for offline rendering: a GpuContext, an OffscreenTarget and the
// FrameLoop (blend, normals, face pass, readback), with the camera framed on the model's mean. One call per
// frame: coefficients in, FrameImages out (or nothing, for benchmarks). The windowed player drives the same
// FrameLoop with its swapchain target instead.
//
// Frames in flight: submit() records the frame into one of kFramesInFlight slots and returns without
// waiting, so the host can convert / write the previous frame (EXR, PNG) while the device renders this one;
// collect() waits for a frame and reads it back. Only the host readback copies are per slot.
#pragma once

#include <array>
#include <memory>
#include <span>
#include <vector>

#include "camera.h"
#include "common/dense_model.h"
#include "frame_loop.h"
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

class HeadlessRenderer {
 public:
  static constexpr int kFramesInFlight = FrameLoop::kFramesInFlight;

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
  FrameProfile profile(int slot) const { return loop_->profile(slot); }
  // Host milliseconds spent recording + submitting the last submit() (excluding the wait for the slot).
  double last_record_ms() const { return loop_->last_record_ms(); }

  GpuContext& context() { return *context_; }
  const DenseBlender& blender() const { return loop_->blender(); }
  const Camera& camera() const { return camera_; }
  VkSampleCountFlagBits samples() const { return target_->samples(); }

 private:
  // Declaration order = creation order; destruction runs in reverse, the context last.
  std::unique_ptr<GpuContext> context_;
  std::unique_ptr<OffscreenTarget> target_;
  std::unique_ptr<FrameLoop> loop_;
  Camera camera_;
  HeadlessOptions options_;
  std::array<bool, kFramesInFlight> readback_pending_{};  // per slot: host copies not collected yet
};

}  // namespace dh
