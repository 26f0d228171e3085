#include "track/track_gltf.h"

#include "common/error.h"

namespace dh {

WeightAnimation weight_animation(const Track& track, const std::string& name) {
  WeightAnimation a;
  a.name = name;
  a.times.resize(size_t(track.frame_count()));
  for (int i = 0; i < track.frame_count(); ++i) a.times[size_t(i)] = static_cast<float>(track.times[i]);
  a.weights.assign(track.coefficients.data(),
                   track.coefficients.data() + track.coefficients.size());  // row-major
  return a;
}

void write_model_with_track(const std::filesystem::path& path, const DenseModel& model, const Track& track,
                            const std::string& name) {
  if (track.mode_count() != model.mode_count())
    throw Error(path.string() + ": the track has " + std::to_string(track.mode_count()) +
                " coefficients per frame, the model " + std::to_string(model.mode_count()) + " modes");
  write_dense_model_glb(path, model, weight_animation(track, name));
}

}  // namespace dh
