#include "headless_renderer.h"

#include <chrono>

#include "common/error.h"
#include "vk_check.h"

namespace dh {

namespace {
constexpr uint32_t kStamps = 4;  // start, after blend, after normals, after the face pass (+ copies)
}

HeadlessRenderer::HeadlessRenderer(const DenseModel& model, const HeadlessOptions& options) : options_(options) {
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384)
    throw Error("image size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                " out of range (1..16384)");
  context_ = std::make_unique<GpuContext>(options.gpu);
  blender_ = std::make_unique<DenseBlender>(*context_, blend_geometry(model));
  target_ = std::make_unique<OffscreenTarget>(*context_, uint32_t(options.width), uint32_t(options.height),
                                              context_->msaa_samples(options.msaa), options.data_channels,
                                              kFramesInFlight);
  renderer_ = std::make_unique<FaceRenderer>(*context_, *target_, model.mean, options.face);
  camera_ = frame_camera({model.mean.positions.data(), size_t(model.mean.positions.size())},
                         float(options.width) / float(options.height), options.camera);
  if (options.markers && model.sparse && model.sparse->mode_count() == model.mode_count()) sparse_ = model.sparse;

  const VkDevice dev = context_->device();
  try {
    auto alloc = vk_info<VkCommandBufferAllocateInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO);
    alloc.commandPool = context_->command_pool();  // RESET_COMMAND_BUFFER: each slot is re-recorded
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    auto fence_info = vk_info<VkFenceCreateInfo>(VK_STRUCTURE_TYPE_FENCE_CREATE_INFO);
    for (Slot& s : slots_) {
      VK_CHECK(vkAllocateCommandBuffers(dev, &alloc, &s.cmd));
      VK_CHECK(vkCreateFence(dev, &fence_info, nullptr, &s.fence));
    }
    if (options.profile && context_->timestamp_period_ns() > 0) {
      auto info = vk_info<VkQueryPoolCreateInfo>(VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO);
      info.queryType = VK_QUERY_TYPE_TIMESTAMP;
      info.queryCount = kStamps * kFramesInFlight;
      VK_CHECK(vkCreateQueryPool(dev, &info, nullptr, &queries_));
    }
  } catch (...) {
    destroy_frames();
    throw;
  }
}

HeadlessRenderer::~HeadlessRenderer() { destroy_frames(); }

void HeadlessRenderer::destroy_frames() {
  if (!context_) return;
  const VkDevice dev = context_->device();
  vkDeviceWaitIdle(dev);
  for (Slot& s : slots_) {
    if (s.fence) vkDestroyFence(dev, s.fence, nullptr);
    if (s.cmd) vkFreeCommandBuffers(dev, context_->command_pool(), 1, &s.cmd);
    s = Slot{};
  }
  if (queries_) vkDestroyQueryPool(dev, queries_, nullptr);
  queries_ = VK_NULL_HANDLE;
}

void HeadlessRenderer::record(VkCommandBuffer cmd, std::span<const float> alpha, int slot) {
  const uint32_t q0 = kStamps * uint32_t(slot);
  if (queries_) {
    vkCmdResetQueryPool(cmd, queries_, q0, kStamps);
    vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, queries_, q0);
  }
  blender_->record_blend(cmd, alpha);
  if (queries_) vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, queries_, q0 + 1);
  blender_->record_normals(cmd);
  if (queries_) vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, queries_, q0 + 2);
  Overlays overlays;
  overlays.wireframe = options_.wireframe;
  if (sparse_) {  // sparse shape X = mean + modes·α (paper eq. 2), few markers: on the host
    Eigen::VectorXd a(alpha.size());
    for (size_t k = 0; k < alpha.size(); ++k) a[k] = alpha[k];
    const Eigen::VectorXd x = sparse_->mean + sparse_->modes * a;
    marker_positions_.assign(x.data(), x.data() + x.size());
    overlays.markers = marker_positions_;  // copied into the command buffer by vkCmdUpdateBuffer
  }
  target_->set_readback_slot(slot);
  renderer_->record(cmd, *target_, *blender_, blender_->bounds(alpha), camera_.view, camera_.proj,
                    options_.lighting, overlays);
  if (queries_) vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, queries_, q0 + 3);
}

void HeadlessRenderer::wait_slot(int slot) {
  Slot& s = slots_.at(slot);
  if (!s.pending) return;
  VK_CHECK(vkWaitForFences(context_->device(), 1, &s.fence, VK_TRUE, UINT64_MAX));
  s.pending = false;
  if (queries_) {
    uint64_t ticks[kStamps];
    VK_CHECK(vkGetQueryPoolResults(context_->device(), queries_, kStamps * uint32_t(slot), kStamps, sizeof ticks,
                                   ticks, sizeof(uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    const double ms = context_->timestamp_period_ns() * 1e-6;
    profiles_[slot] = {double(ticks[1] - ticks[0]) * ms, double(ticks[2] - ticks[1]) * ms,
                       double(ticks[3] - ticks[2]) * ms};
  }
}

int HeadlessRenderer::submit(std::span<const float> alpha, bool readback) {
  const int slot = next_slot_;
  Slot& s = slots_[slot];
  if (s.readback) throw Error("engine: frame in slot " + std::to_string(slot) + " submitted again before collect()");
  wait_slot(slot);
  const auto t0 = std::chrono::steady_clock::now();
  const VkDevice dev = context_->device();
  VK_CHECK(vkResetFences(dev, 1, &s.fence));
  auto begin = vk_info<VkCommandBufferBeginInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO);
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(s.cmd, &begin));  // implicitly resets (pool has RESET_COMMAND_BUFFER)
  target_->set_readback(readback);
  record(s.cmd, alpha, slot);
  VK_CHECK(vkEndCommandBuffer(s.cmd));
  auto cmd_info = vk_info<VkCommandBufferSubmitInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO);
  cmd_info.commandBuffer = s.cmd;
  auto submit = vk_info<VkSubmitInfo2>(VK_STRUCTURE_TYPE_SUBMIT_INFO_2);
  submit.commandBufferInfoCount = 1;
  submit.pCommandBufferInfos = &cmd_info;
  VK_CHECK(vkQueueSubmit2(context_->queue(), 1, &submit, s.fence));
  s.pending = true;
  s.readback = readback;
  last_record_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  next_slot_ = (slot + 1) % kFramesInFlight;
  return slot;
}

FrameImages HeadlessRenderer::collect(int slot) {
  wait_slot(slot);
  Slot& s = slots_.at(slot);
  if (!s.readback) return {};
  s.readback = false;
  return target_->read(slot);
}

void HeadlessRenderer::wait_idle() {
  for (int i = 0; i < kFramesInFlight; ++i) wait_slot(i);
}

FrameImages HeadlessRenderer::render(std::span<const float> alpha) { return collect(submit(alpha, true)); }

void HeadlessRenderer::render_without_readback(std::span<const float> alpha) { collect(submit(alpha, false)); }

}  // namespace dh
