// The ground truth of a sample dataset (DIR/truth/), its format and its reader, for tests in every area.
//
// Format. DIR/truth/truth.json (the index, small things inline) plus raw little-endian arrays, each
// described in truth.json as {"file": …, "dtype": "float32"|"float64"|"int32"|"uint8", "shape": […]},
// C order (last index fastest):
//   face_basis.bin                   the ICT face: neutral + S shape deltas (mm), triangles, corner UVs
//                                    (layout: assets/ATTRIBUTION.md; load_face_basis reads it)
//   marker_positions_head.bin        float32 [T, N, 3]  noise-free markers, head frame (mm)
//   marker_positions_capture.bin     float32 [T, N, 3]  noise-free markers, capture frame = R_t · head + t_t
//   observed.bin                     uint8   [T, N]     1 = in markers.c3d/.trc in that frame
//   weights.bin                      float32 [T, S]     ICT shape weights per frame
//   head_rotation.bin                float64 [T, 3, 3]  R_t (row-major)
//   head_translation.bin             float64 [T, 3]     t_t (mm)
//   scans/<label>_triangles.bin      int32   [V]        per scan vertex: ICT triangle of its true location
//   scans/<label>_barycentrics.bin   float32 [V, 3]     … and barycentrics in it
//   scans/<label>_true_positions.bin float32 [V, 3]     noise-free position, head frame (mm)
// truth.json also holds: seed, capture, rate, labels, marker regions/triangles/barycentrics/buckets,
// each scan's label, weights (S), rotation (3×3) and translation (scan = R · head + t), noise levels and
// the measured statistics.
//
// Ground-truth dense face of frame t (head frame, mm):  X_t = neutral + Σ_k weights[t, k] · delta_k;
// a surface location (f, b) on it is Σ_j b_j X_t[triangles(f, j)]; in the capture frame R_t X_t + t_t.
// A scan vertex's true position in scanner coordinates is R_scan · p + t_scan with p its location on
// X(scan weights).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "common/marker_sequence.h"
#include "synth/face_basis.h"

namespace dh {

struct SampleDataset;

struct ScanTruth {
  std::string label;
  std::filesystem::path file;       // DIR/scans/<label>.ply
  std::vector<float> weights;       // S
  Eigen::Matrix3d rotation;         // scan = units_per_mm · (rotation · head + translation)
  Eigen::Vector3d translation;      // mm
  double units_per_mm = 1.0;        // the scan file's unit (absent from older truth files: 1)
  std::vector<int> location_triangles;  // V
  RowMatrixX3f location_barycentrics;   // V × 3
  RowMatrixX3f true_positions;          // V × 3, head frame, noise-free
  int vertex_count() const { return static_cast<int>(location_triangles.size()); }
};

struct SampleTruth {
  std::filesystem::path dir;  // the dataset folder (truth/ inside)
  std::uint64_t seed = 0;
  std::string capture;
  double rate_hz = 120.0;
  double marker_noise_mm = 0, scan_noise_mm = 0;
  FaceBasis face;
  std::vector<std::string> labels;          // N
  std::vector<std::string> regions;         // N: head, face, lip_upper_outer, …
  std::vector<int> marker_triangles;        // N
  RowMatrixX3f marker_barycentrics;         // N × 3
  RowMatrixXf positions_head;               // T × 3N
  RowMatrixXf positions_capture;            // T × 3N
  RowMatrixXu8 observed;                    // T × N
  RowMatrixXf weights;                      // T × S
  std::vector<Eigen::Matrix3d> head_rotation;     // T
  std::vector<Eigen::Vector3d> head_translation;  // T
  std::vector<ScanTruth> scans;

  int frame_count() const { return static_cast<int>(weights.rows()); }
  int marker_count() const { return static_cast<int>(labels.size()); }
  const ScanTruth* scan(const std::string& label) const;  // nullptr when absent
  std::vector<int> lip_markers() const;
  // Ground-truth dense face (V × 3, head frame) for frame t, or for any S weights.
  RowMatrixX3f dense_frame(int t) const;
  RowMatrixX3f dense_shape(const std::vector<float>& weights) const;
};

// Reads DIR/truth/. Throws dh::Error naming the file and what was expected.
SampleTruth load_sample_truth(const std::filesystem::path& dir);

// Writes DIR/truth/ for a dataset (write_sample calls it).
void write_sample_truth(const std::filesystem::path& dir, const SampleDataset& dataset);

}  // namespace dh
