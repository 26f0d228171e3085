// A track embedded in model.glb as a glTF animation of the morph weights (formats/dense_model_io.h,
// WeightAnimation): three.js, Blender and Babylon play it with the model, times in seconds, LINEAR.
#pragma once

#include <filesystem>
#include <string>

#include "common/dense_model.h"
#include "formats/dense_model_io.h"
#include "track/track.h"

namespace dh {

// The track's rows as animation keys (times as float, which must stay strictly increasing).
WeightAnimation weight_animation(const Track& track, const std::string& name = "track");

// write_dense_model_glb with the track as animations[0]. Throws dh::Error naming `path` when the track's
// mode count differs from the model's. Atomic.
void write_model_with_track(const std::filesystem::path& path, const DenseModel& model, const Track& track,
                            const std::string& name = "track");

}  // namespace dh
