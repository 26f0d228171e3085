#include "sparse/sparse_model_file.h"

namespace dh {

SparseModelFile make_sparse_model_file(const SparseModesResult& result, const SparseModesOptions& options) {
  SparseModelFile f;
  f.model = result.model;
  f.rigid_pattern = options.rigid_pattern;
  f.total_variance = result.pca.total_variance;
  f.input_frames = result.input_frames;
  f.aligned_frames = static_cast<int>(result.head.aligned_frames.size());
  f.used_frames = static_cast<int>(result.pca_frames.size());
  f.excluded_frames = result.excluded_frames;
  f.frames_without_markers = result.frames_without_markers;
  f.frames_only_rigid = result.frames_only_rigid;
  f.residual_median_mm = result.head.residual_median_mm;
  f.residual_max_mm = result.head.residual_max_mm;
  f.pose_smoothing_frames = result.head.pose_smoothing;
  f.smoothing_change_median_deg = result.head.smoothing_change_median_deg;
  f.smoothing_change_max_deg = result.head.smoothing_change_max_deg;
  f.dropped_markers = result.dropped_markers;
  f.variance_target = options.variance;
  f.initialisation = to_string(result.pca.initialisation);
  f.initialisation_note = result.pca.initialisation_note;
  f.patterns = result.pca.patterns;
  f.tolerance = options.tolerance;
  f.max_iterations = options.max_iterations;
  f.iterations = result.pca.iterations;
  f.stop_reason = to_string(result.pca.stop_reason);
  f.stop_message = result.pca.stop_message;
  for (const PcaIteration& it : result.pca.log)
    f.log.push_back({it.iteration, it.objective, it.rms_mm, it.relative_decrease});
  f.warnings = result.warnings;
  return f;
}

namespace {

PcaInitialisation initialisation_from(const std::string& name) {
  return name == to_string(PcaInitialisation::MeanImputedPca) ? PcaInitialisation::MeanImputedPca
                                                              : PcaInitialisation::ReducedPca;
}

PcaStopReason stop_reason_from(const std::string& name) {
  for (const PcaStopReason r :
       {PcaStopReason::Tolerance, PcaStopReason::MaxIterations, PcaStopReason::ZeroResidual})
    if (name == to_string(r)) return r;
  return PcaStopReason::MaxIterations;
}

}  // namespace

SparseModesResult sparse_modes_from_file(const SparseModelFile& f) {
  SparseModesResult r;
  r.model = f.model;
  r.input_frames = f.input_frames;
  r.excluded_frames = f.excluded_frames;
  std::vector<char> excluded(static_cast<size_t>(f.input_frames), 0);
  for (int t : f.excluded_frames) excluded[static_cast<size_t>(t)] = 1;
  for (int t = 0; t < f.input_frames; ++t)
    if (!excluded[static_cast<size_t>(t)]) r.pca_frames.push_back(t);
  r.frames_without_markers = f.frames_without_markers;
  r.frames_only_rigid = f.frames_only_rigid;
  r.dropped_markers = f.dropped_markers;
  r.warnings = f.warnings;
  r.head.residual_median_mm = f.residual_median_mm;
  r.head.residual_max_mm = f.residual_max_mm;
  r.head.pose_smoothing = f.pose_smoothing_frames;
  r.head.smoothing_change_median_deg = f.smoothing_change_median_deg;
  r.head.smoothing_change_max_deg = f.smoothing_change_max_deg;
  PcaMissingResult& pca = r.pca;
  pca.mean = f.model.mean;
  pca.modes = f.model.modes;
  pca.sigma = f.model.sigma;
  pca.explained_variance = f.model.explained_variance;
  pca.total_variance = f.total_variance;
  pca.always_observed = f.model.always_observed;
  pca.observation_rate = f.model.observation_rate;
  pca.initialisation = initialisation_from(f.initialisation);
  pca.initialisation_note = f.initialisation_note;
  for (const SparseModelFileIteration& it : f.log)
    pca.log.push_back({it.iteration, it.objective, it.rms_mm, it.relative_decrease});
  pca.iterations = f.iterations;
  pca.stop_reason = stop_reason_from(f.stop_reason);
  pca.stop_message = f.stop_message;
  pca.patterns = f.patterns;
  return r;
}

}  // namespace dh
