// FrameLoop: the one frame loop of the engine, shared by the headless renderer and the windowed player.
// Per frame, into any RenderTarget (render_target.h):
//
//   acquire (swapchain) → blend → normals → face pass → finish_face_pass (post-process) → overlay pass
//   (the caller's, e.g. the player's UI) → end_frame (readback or transition to present) → submit → present
//
// It owns the model on the GPU (DenseBlender), the face pass (FaceRenderer) and kFramesInFlight frame slots
// (command buffer, fence, image-ready semaphore): submit() waits only for the frame that last used its slot,
// so the host prepares frame i + 1 (or writes frame i to disk) while the device renders. The frames share
// the model buffers and the attachments; the barriers at the start of each frame order it after the
// previous one on the queue. Optional timestamps around the phases (FrameProfile).
//
// The loop knows nothing of windows or UI: a target that presents brings its own surface, and the overlay
// pass is a callback that records into the target's overlay_view().
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "camera.h"
#include "common/dense_model.h"
#include "dense_blender.h"
#include "face_renderer.h"
#include "gpu_context.h"
#include "render_target.h"

namespace dh {

// Device time of one frame's phases (ms), from timestamp queries; all zero without profiling.
struct FrameProfile {
  double blend_ms = 0;    // coefficient upload + blend compute
  double normals_ms = 0;  // face normals + vertex normal gather
  double render_ms = 0;   // the face pass: clears, raster, shading, MSAA resolve, post-process, overlays, copies
};

// What one frame shows.
struct FrameInput {
  std::span<const float> alpha;  // q mode coefficients (paper eq. 3)
  const Camera* camera = nullptr;
  bool wireframe = false;
  bool markers = false;  // the sparse markers, when the model has a sparse model with as many modes
  bool textured = true;  // false: a plain skin tone
  // A second pose to compare with (q floats): the face is coloured by how far each vertex of that pose is
  // from this one (heat map, 0 … heat_full_scale_mm). Empty: no heat map.
  std::span<const float> compare_alpha;
  float heat_full_scale_mm = 5.0f;
  Lighting lighting;
  // Recorded after the face pass (and its post-process), before end_frame; draws onto overlay_view().
  std::function<void(VkCommandBuffer)> overlay_pass;
};

struct FrameLoopOptions {
  FaceRendererOptions face;  // benchmarks: flat fragment shader, whole-target render area
  bool profile = false;      // timestamps around the phases of every frame
};

class FrameLoop {
 public:
  static constexpr int kFramesInFlight = 2;

  // `model` is uploaded (it need not outlive the loop; its sparse model is copied for the marker overlay).
  // `target` gives the formats and sample count the pipelines are built for: every target later passed to
  // submit() must have the same ones (a re-created swapchain keeps them).
  FrameLoop(GpuContext& context, const DenseModel& model, const RenderTarget& target,
            const FrameLoopOptions& options = {});
  ~FrameLoop();
  FrameLoop(const FrameLoop&) = delete;
  FrameLoop& operator=(const FrameLoop&) = delete;

  // The slot the next submit() records into (an offscreen target picks its readback copy by it).
  int next_slot() const { return next_slot_; }
  // Waits for the slot's previous frame, acquires, records and submits the frame (and presents it when
  // the target presents). Returns the slot, or nullopt when the target is out of date (nothing was
  // submitted; re-create the target and call again).
  std::optional<int> submit(RenderTarget& target, const FrameInput& input);
  // Waits for the frame in `slot` (no-op when none is pending).
  void wait(int slot);
  void wait_idle();

  // Phases of the last frame waited for in `slot` (profile option).
  FrameProfile profile(int slot) const { return profiles_.at(size_t(slot)); }
  // Host milliseconds spent recording + submitting the last submit() (excluding the wait for the slot).
  double last_record_ms() const { return last_record_ms_; }

  GpuContext& context() const { return context_; }
  const DenseBlender& blender() const { return *blender_; }
  const FaceRenderer& face_renderer() const { return *renderer_; }

 private:
  struct Slot {
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    VkSemaphore image_ready = VK_NULL_HANDLE;
    bool pending = false;  // submitted, not waited for
  };
  void create_slots(bool profile);
  void destroy_slots();
  void record(VkCommandBuffer cmd, RenderTarget& target, const FrameInput& input, int slot);
  void submit_commands(const Slot& slot, const RenderTarget& target);
  void stamp(VkCommandBuffer cmd, int slot, uint32_t phase) const;

  GpuContext& context_;
  std::unique_ptr<DenseBlender> blender_;
  std::unique_ptr<FaceRenderer> renderer_;
  std::optional<SparseModel> sparse_;
  std::vector<float> marker_positions_;  // the current frame's markers (3N, mm), copied into the commands
  std::array<Slot, kFramesInFlight> slots_{};
  std::array<FrameProfile, kFramesInFlight> profiles_{};
  VkQueryPool queries_ = VK_NULL_HANDLE;  // kStamps per slot
  int next_slot_ = 0;
  double last_record_ms_ = 0;
};

}  // namespace dh
