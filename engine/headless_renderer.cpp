#include "headless_renderer.h"

#include "common/error.h"

namespace dh {

HeadlessRenderer::HeadlessRenderer(const DenseModel& model, const HeadlessOptions& options) : options_(options) {
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384)
    throw Error("image size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                " out of range (1..16384)");
  context_ = std::make_unique<GpuContext>(options.gpu);
  target_ = std::make_unique<OffscreenTarget>(*context_, uint32_t(options.width), uint32_t(options.height),
                                              context_->msaa_samples(options.msaa), options.data_channels,
                                              kFramesInFlight);
  loop_ = std::make_unique<FrameLoop>(*context_, model, *target_, FrameLoopOptions{options.face, options.profile});
  camera_ = model_camera(camera_subjects(model), float(options.width) / float(options.height), options.camera);
}

HeadlessRenderer::~HeadlessRenderer() = default;

int HeadlessRenderer::submit(std::span<const float> alpha, bool readback) {
  const int slot = loop_->next_slot();
  if (readback_pending_[size_t(slot)])
    throw Error("engine: frame in slot " + std::to_string(slot) + " submitted again before collect()");
  FrameInput input;
  input.alpha = alpha;
  input.camera = &camera_;
  input.wireframe = options_.wireframe;
  input.markers = options_.markers;
  input.lighting = options_.lighting;
  target_->set_readback(readback);
  target_->set_readback_slot(slot);
  loop_->submit(*target_, input);  // an offscreen target is never out of date
  readback_pending_[size_t(slot)] = readback;
  return slot;
}

FrameImages HeadlessRenderer::collect(int slot) {
  loop_->wait(slot);
  if (!readback_pending_.at(size_t(slot))) return {};
  readback_pending_[size_t(slot)] = false;
  return target_->read(slot);
}

void HeadlessRenderer::wait_idle() { loop_->wait_idle(); }

FrameImages HeadlessRenderer::render(std::span<const float> alpha) { return collect(submit(alpha, true)); }

void HeadlessRenderer::render_without_readback(std::span<const float> alpha) { collect(submit(alpha, false)); }

}  // namespace dh
