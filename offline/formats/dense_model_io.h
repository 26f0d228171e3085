// model.glb: the DenseModel as glTF 2.0 binary. Mean mesh = POSITION/NORMAL/TEXCOORD_0 of one primitive,
// mode k = morph target k (POSITION and NORMAL deltas), mesh.extras.targetNames, mesh.weights all zero,
// texture embedded. Everything glTF has no slot for (units, σ, explained variance, viseme table, the
// sparse model) lives in the top-level `extras`.
#pragma once

#include <filesystem>

#include "common/dense_model.h"

namespace dh {

void write_dense_model_glb(const std::filesystem::path& path, const DenseModel& model);  // atomic
DenseModel read_dense_model_glb(const std::filesystem::path& path);

}  // namespace dh
