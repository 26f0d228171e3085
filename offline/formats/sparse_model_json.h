// sparse.json: the sparse model (paper §3) and how it was obtained, as `densehead sparse` writes it.
// Written atomically (common/atomic_file.h); read back by `densehead build --sparse` and the tests.
//
// Schema (version 1). Positions in mm, in the head frame; N markers, q modes; indices are 0-based into
// "labels". The members marked * are the SparseModel itself, in the one JSON form model.glb's
// extras.sparse uses too (sparse_model_to_json / sparse_model_from_json below):
// {
//   "format": "densehead-sparse-model",  "version": 1,  "units": "mm",
//   "labels": [N strings],                     *  marker names, model order
//   "rate_hz": 120.0,                          *  capture rate
//   "rigid_pattern": "^HEAD",                     SparseModesOptions::rigid_pattern
//   "rigid_markers": [indices],                *  markers that define the head frame
//   "rigid_reference": [[x,y,z], …],           *  their reference configuration (one per rigid marker)
//   "always_observed": [indices],              *  R: markers seen in every used frame (paper eq. 1)
//   "mean": [[x,y,z] × N],                     *  X̄
//   "modes": [[[x,y,z] × N] × q],              *  u_k: orthonormal over the 3N coordinates, σ descending
//   "sigma": [q],                              *  standard deviation of α_k over the frames (mm)
//   "explained_variance": [q],                 *  σ_k² / total variance (fraction)
//   "total_variance": number,                     per frame, mm²: Σ σ_k² + residual variance of all markers
//   "observation_rate": [N],                   *  fraction of used frames each marker is seen in
//   "triangles": [[a,b,c], …],                 *  sparse triangulation (only once the dense stage adds it)
//   "head_motion": {
//     "input_frames": T, "aligned_frames": count, "used_frames": count,
//     "excluded_frames": [input frame indices not used],
//     "frames_without_markers": count, "frames_only_rigid": count,
//     "residual_median_mm": number, "residual_max_mm": number,  (per-frame RMS rigid-fit residual)
//     "pose_smoothing_frames": W,                (half window of the pose smoothing, 0 = off)
//     "smoothing_change_median_deg": number, "smoothing_change_max_deg": number
//                                                (angle between per-frame fit and smoothed rotation)
//   },                                           (the last three are optional when reading)
//   "dropped_markers": [labels],                 never observed: not in the model
//   "pca": {
//     "modes": q, "variance_target": v or null, "initialisation": "reduced-pca" | "mean-imputed-pca",
//     "initialisation_note": string, "patterns": count,
//     "tolerance": number, "max_iterations": count,
//     "iterations": count, "stop_reason": "tolerance" | "max-iterations" | "zero-residual",
//     "stop_message": string,
//     "log": [{"iteration": k, "objective": J (mm²), "rms_mm": sqrt(J / #observations),
//              "relative_decrease": (J_prev − J) / J_prev}, …]
//   },
//   "warnings": [strings]
// }
#pragma once

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "common/sparse_model.h"

namespace dh {

// One entry of the EM log (sparse/pca_missing.h: PcaIteration).
struct SparseModelFileIteration {
  int iteration = 0;
  double objective = 0, rms_mm = 0, relative_decrease = 0;
};

// Everything sparse.json holds (sparse/sparse_modes.h: sparse_model_file makes it from a result).
struct SparseModelFile {
  SparseModel model;
  std::string rigid_pattern;
  double total_variance = 0;
  // head_motion
  int input_frames = 0, aligned_frames = 0, used_frames = 0;
  std::vector<int> excluded_frames;
  int frames_without_markers = 0, frames_only_rigid = 0;
  double residual_median_mm = 0, residual_max_mm = 0;
  int pose_smoothing_frames = 0;
  double smoothing_change_median_deg = 0, smoothing_change_max_deg = 0;
  std::vector<std::string> dropped_markers;
  // pca
  double variance_target = 0;  // 0 = q was given
  std::string initialisation, initialisation_note;
  int patterns = 0;
  double tolerance = 0;
  int max_iterations = 0;
  int iterations = 0;
  std::string stop_reason, stop_message;
  std::vector<SparseModelFileIteration> log;
  std::vector<std::string> warnings;
};

// Throws dh::Error naming the file when it cannot be written (nothing is left under `path` then).
void write_sparse_model_json(const std::filesystem::path& path, const SparseModelFile& file);
std::string sparse_model_json_text(const SparseModelFile& file);

// Throws dh::Error "FILE: at /json/pointer: what was expected" for bad JSON or a bad structure.
SparseModelFile read_sparse_model_json(const std::filesystem::path& path);

// The SparseModel members marked * above, into `object` (triangles only when there are some).
void sparse_model_to_json(const SparseModel& model, nlohmann::json& object);
// … and back from `object`, found at JSON pointer `where` of `file` (for the messages: "FILE: at
// /extras/sparse/mean/3: expected …"). Throws dh::Error.
SparseModel sparse_model_from_json(const nlohmann::json& object, const std::string& file,
                                   const std::string& where);

}  // namespace dh
