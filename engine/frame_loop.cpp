#include "frame_loop.h"

#include <chrono>

#include "common/error.h"
#include "common/linear_shape.h"
#include "vk_check.h"

namespace dh {

namespace {
// Timestamps per frame: start, after the blend, after the normals, after everything else.
constexpr uint32_t kStamps = 4;
}  // namespace

FrameLoop::FrameLoop(GpuContext& context, const DenseModel& model, const RenderTarget& target,
                     const FrameLoopOptions& options)
    : context_(context) {
  const ModelGeometry geometry = model_geometry(model);  // face and parts, uploaded here, not kept
  blender_ = std::make_unique<DenseBlender>(context, blend_geometry(geometry));
  renderer_ = std::make_unique<FaceRenderer>(context, target, geometry, model.mean.texture, options.face);
  if (model.sparse && model.sparse->mode_count() == model.mode_count()) sparse_ = model.sparse;
  try {
    create_slots(options.profile);
  } catch (...) {
    destroy_slots();
    throw;
  }
}

FrameLoop::~FrameLoop() { destroy_slots(); }

void FrameLoop::create_slots(bool profile) {
  const VkDevice dev = context_.device();
  auto alloc = vk_info<VkCommandBufferAllocateInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO);
  alloc.commandPool = context_.command_pool();  // RESET_COMMAND_BUFFER: each slot is re-recorded
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  auto fence_info = vk_info<VkFenceCreateInfo>(VK_STRUCTURE_TYPE_FENCE_CREATE_INFO);
  auto semaphore_info = vk_info<VkSemaphoreCreateInfo>(VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO);
  for (Slot& s : slots_) {
    VK_CHECK(vkAllocateCommandBuffers(dev, &alloc, &s.cmd));
    VK_CHECK(vkCreateFence(dev, &fence_info, nullptr, &s.fence));
    VK_CHECK(vkCreateSemaphore(dev, &semaphore_info, nullptr, &s.image_ready));
  }
  if (profile && context_.timestamp_period_ns() > 0) {
    auto info = vk_info<VkQueryPoolCreateInfo>(VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO);
    info.queryType = VK_QUERY_TYPE_TIMESTAMP;
    info.queryCount = kStamps * kFramesInFlight;
    VK_CHECK(vkCreateQueryPool(dev, &info, nullptr, &queries_));
  }
}

void FrameLoop::destroy_slots() {
  const VkDevice dev = context_.device();
  vkDeviceWaitIdle(dev);
  for (Slot& s : slots_) {
    if (s.image_ready) vkDestroySemaphore(dev, s.image_ready, nullptr);
    if (s.fence) vkDestroyFence(dev, s.fence, nullptr);
    if (s.cmd) vkFreeCommandBuffers(dev, context_.command_pool(), 1, &s.cmd);
    s = Slot{};
  }
  if (queries_) vkDestroyQueryPool(dev, queries_, nullptr);
  queries_ = VK_NULL_HANDLE;
}

void FrameLoop::stamp(VkCommandBuffer cmd, int slot, uint32_t phase) const {
  if (!queries_) return;
  const uint32_t first = kStamps * uint32_t(slot);
  if (phase == 0) vkCmdResetQueryPool(cmd, queries_, first, kStamps);
  vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, queries_, first + phase);
}

void FrameLoop::record(VkCommandBuffer cmd, RenderTarget& target, const FrameInput& input, int slot) {
  if (input.alpha.size() != size_t(blender_->mode_count()))
    throw Error("engine: a frame has " + std::to_string(input.alpha.size()) + " coefficients, the model " +
                std::to_string(blender_->mode_count()) + " modes");
  if (!input.camera) throw Error("engine: a frame without a camera");
  stamp(cmd, slot, 0);
  blender_->record_blend(cmd, input.alpha);
  stamp(cmd, slot, 1);
  blender_->record_normals(cmd);
  SurfaceStyle style;
  style.textured = input.textured;
  if (!input.compare_alpha.empty()) {
    blender_->record_difference(cmd, input.alpha, input.compare_alpha);
    style.heat_map = true;
    style.heat_full_scale_mm = input.heat_full_scale_mm;
  }
  stamp(cmd, slot, 2);
  Overlays overlays;
  overlays.wireframe = input.wireframe;
  if (input.markers && sparse_) {  // sparse shape X = mean + modes·α (paper eq. 2), few markers: on the host
    Eigen::VectorXd a(input.alpha.size());
    for (size_t k = 0; k < input.alpha.size(); ++k) a[Eigen::Index(k)] = input.alpha[k];
    const Eigen::VectorXd x = linear_shape(sparse_->mean, sparse_->modes, a);
    marker_positions_.assign(x.data(), x.data() + x.size());
    overlays.markers = marker_positions_;  // copied into the command buffer by vkCmdUpdateBuffer
  }
  renderer_->record(cmd, target, *blender_, blender_->bounds(input.alpha), input.camera->view, input.camera->proj,
                    input.lighting, overlays, style);
  target.finish_face_pass(cmd);
  if (input.overlay_pass) input.overlay_pass(cmd);
  target.end_frame(cmd);
  stamp(cmd, slot, 3);
}

void FrameLoop::wait(int slot) {
  Slot& s = slots_.at(size_t(slot));
  if (!s.pending) return;
  VK_CHECK(vkWaitForFences(context_.device(), 1, &s.fence, VK_TRUE, UINT64_MAX));
  s.pending = false;
  if (!queries_) return;
  uint64_t ticks[kStamps];
  VK_CHECK(vkGetQueryPoolResults(context_.device(), queries_, kStamps * uint32_t(slot), kStamps, sizeof ticks, ticks,
                                 sizeof(uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
  const double ms = context_.timestamp_period_ns() * 1e-6;
  profiles_[size_t(slot)] = {double(ticks[1] - ticks[0]) * ms, double(ticks[2] - ticks[1]) * ms,
                             double(ticks[3] - ticks[2]) * ms};
}

void FrameLoop::wait_idle() {
  for (int i = 0; i < kFramesInFlight; ++i) wait(i);
}

// A presenting target's frame waits for its image (at the colour output stage: the blend and the
// normals may run before the image is released) and signals the target's semaphore for present().
void FrameLoop::submit_commands(const Slot& slot, const RenderTarget& target) {
  auto cmd_info = vk_info<VkCommandBufferSubmitInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO);
  cmd_info.commandBuffer = slot.cmd;
  auto wait = vk_info<VkSemaphoreSubmitInfo>(VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO);
  wait.semaphore = slot.image_ready;
  wait.stageMask = VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_2_TRANSFER_BIT;
  auto signal = vk_info<VkSemaphoreSubmitInfo>(VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO);
  signal.semaphore = target.rendered_semaphore();
  signal.stageMask = VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT;
  auto submit = vk_info<VkSubmitInfo2>(VK_STRUCTURE_TYPE_SUBMIT_INFO_2);
  submit.commandBufferInfoCount = 1;
  submit.pCommandBufferInfos = &cmd_info;
  if (target.presents()) {
    submit.waitSemaphoreInfoCount = 1;
    submit.pWaitSemaphoreInfos = &wait;
    submit.signalSemaphoreInfoCount = 1;
    submit.pSignalSemaphoreInfos = &signal;
  }
  VK_CHECK(vkQueueSubmit2(context_.queue(), 1, &submit, slot.fence));
}

std::optional<int> FrameLoop::submit(RenderTarget& target, const FrameInput& input) {
  const int index = next_slot_;
  Slot& s = slots_[size_t(index)];
  wait(index);
  const auto t0 = std::chrono::steady_clock::now();
  if (!target.acquire(s.image_ready)) return std::nullopt;
  const VkDevice dev = context_.device();
  VK_CHECK(vkResetFences(dev, 1, &s.fence));
  auto begin = vk_info<VkCommandBufferBeginInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO);
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(s.cmd, &begin));  // implicitly resets (pool has RESET_COMMAND_BUFFER)
  record(s.cmd, target, input, index);
  VK_CHECK(vkEndCommandBuffer(s.cmd));
  submit_commands(s, target);
  s.pending = true;
  if (target.presents()) target.present(context_.queue());
  last_record_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  next_slot_ = (index + 1) % kFramesInFlight;
  return index;
}

}  // namespace dh
