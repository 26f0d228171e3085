#include "headless_renderer.h"

#include "common/error.h"

namespace dh {

HeadlessRenderer::HeadlessRenderer(const DenseModel& model, const HeadlessOptions& options) : options_(options) {
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384)
    throw Error("image size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                " out of range (1..16384)");
  context_ = std::make_unique<GpuContext>(options.gpu);
  blender_ = std::make_unique<DenseBlender>(*context_, blend_geometry(model));
  target_ = std::make_unique<OffscreenTarget>(*context_, uint32_t(options.width), uint32_t(options.height),
                                              context_->msaa_samples(options.msaa));
  renderer_ = std::make_unique<FaceRenderer>(*context_, *target_, model.mean);
  camera_ = frame_camera({model.mean.positions.data(), size_t(model.mean.positions.size())},
                         float(options.width) / float(options.height), options.camera);
  if (options.markers && model.sparse && model.sparse->mode_count() == model.mode_count()) sparse_ = model.sparse;
}

void HeadlessRenderer::record(VkCommandBuffer cmd, std::span<const float> alpha) {
  blender_->record(cmd, alpha);
  Overlays overlays;
  overlays.wireframe = options_.wireframe;
  if (sparse_) {  // sparse shape X = mean + modes·α (paper eq. 2), few markers: on the host
    Eigen::VectorXd a(alpha.size());
    for (size_t k = 0; k < alpha.size(); ++k) a[k] = alpha[k];
    const Eigen::VectorXd x = sparse_->mean + sparse_->modes * a;
    marker_positions_.assign(x.data(), x.data() + x.size());
    overlays.markers = marker_positions_;
  }
  renderer_->record(cmd, *target_, *blender_, camera_.view, camera_.proj, options_.lighting, overlays);
}

FrameImages HeadlessRenderer::render(std::span<const float> alpha) {
  target_->set_readback(true);
  context_->submit_and_wait([&](VkCommandBuffer cmd) { record(cmd, alpha); });
  return target_->read();
}

void HeadlessRenderer::render_without_readback(std::span<const float> alpha) {
  target_->set_readback(false);
  context_->submit_and_wait([&](VkCommandBuffer cmd) { record(cmd, alpha); });
}

}  // namespace dh
