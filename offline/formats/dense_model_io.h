// model.glb: the DenseModel as glTF 2.0 binary. Mean mesh = POSITION/NORMAL/TEXCOORD_0 of one primitive,
// mode k = morph target k (POSITION and NORMAL deltas), mesh.extras.targetNames, mesh.weights all zero,
// texture embedded. Everything glTF has no slot for (units, σ, explained variance, viseme table, the
// sparse model) lives in the top-level `extras`.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "common/dense_model.h"

namespace dh {

// What the file holds (checked by tests/node/: Khronos validator with zero errors, three.js GLTFLoader):
//   accessors: POSITION (with min/max), NORMAL, TEXCOORD_0 (when the mean has UVs), indices (UNSIGNED_INT);
//     per mode k: a POSITION delta (with min/max) and a NORMAL delta. NORMAL deltas are model.normal_modes,
//     or, when that is empty, N(mean + Δ_k) − N(mean) with N = area-weighted vertex normals.
//   meshes[0]: one TRIANGLES primitive with `targets`, `weights` (q zeros), `extras.targetNames` (mode_names,
//     or "mode1"… when empty). The mean's normals are written as given when unit length, else computed.
//   images[0] (PNG in the BIN chunk, name = mean.texture_name) → textures[0] → materials[0] baseColorTexture,
//     when the mean has a texture. Per-corner UVs (Mesh::corner_uvs) are not written: glTF UVs are per
//     vertex.
//   extras: {"densehead_model": 1, "units", "sigma": [q], "explained_variance": [q],
//            "visemes": [{"label", "alpha": [q]}] (in order),
//            "sparse" (when model.sparse): the SparseModel in the one JSON form sparse.json uses too
//              (formats/sparse_model_json.h: "labels", "rate_hz", "mean": [[x,y,z] × N], "modes", "sigma",
//              "explained_variance", "rigid_markers", "rigid_reference", "always_observed",
//              "observation_rate", "triangles" when there are some)}.
// Floats in the BIN chunk and doubles in the JSON read back bit for bit.
// Throws dh::Error naming the file when the model is inconsistent (sizes, NaN/Inf, no modes); nothing is
// left at `path` then.
void write_dense_model_glb(const std::filesystem::path& path, const DenseModel& model);  // atomic

// A coefficient track as a glTF animation of the morph weights: `animations[0]` (named `name`), one channel
// targeting node 0's "weights", sampler LINEAR, input = key times in seconds (float SCALAR accessor with
// min/max), output = K × q weights, key-major (float SCALAR accessor of K·q). Bufferviews without target.
struct WeightAnimation {
  std::string name = "track";
  std::vector<float> times;    // K ≥ 1, seconds, strictly increasing (as floats)
  std::vector<float> weights;  // K × q, key-major: weights[k·q + j] = α_j at times[k]
};
// The model with the animation (same checks as above; also times increasing and K·q finite weights).
void write_dense_model_glb(const std::filesystem::path& path, const DenseModel& model,
                           const WeightAnimation& animation);
// Throws dh::Error naming the file and the place (byte offset, accessor, JSON key) for a file that is not
// glTF 2.0 binary, has no morph targets, accessor counts that disagree, or missing/mistyped extras.
DenseModel read_dense_model_glb(const std::filesystem::path& path);

}  // namespace dh
