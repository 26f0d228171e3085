// The sample dataset with ground truth, what `densehead synth` writes and every later stage is tested on:
// a 120 Hz marker capture of the ICT face driven by a real Live Link capture (with head motion, noise and
// the paper's occlusion pattern), 15 re-tessellated, textured viseme scans in their own scanner
// coordinates, and the truth behind all of it. The folder layout and file formats are documented in
// the README this writes (write_sample) and in sample_truth.h.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "common/marker_sequence.h"
#include "common/mesh.h"
#include "synth/capture_track.h"
#include "synth/face_basis.h"
#include "synth/marker_layout.h"
#include "synth/occlusion_model.h"
#include "synth/scan_synthesis.h"
#include "synth/skin_texture.h"

namespace dh {

struct SynthOptions {
  std::filesystem::path assets_dir;  // holds ict-face/ict_face_basis.bin and livelink/<capture>.csv
  std::string capture = "apfel";     // "apfel", "facial" (bundled) or a path to a Live Link Face CSV
  std::uint64_t seed = 1;
  int repeat = 1;  // play the capture K times (forward, backward, …)
  int frames = 0;  // > 0: exactly T frames instead
  double rate_hz = 120.0;
  double marker_noise_mm = 0.2;  // Gaussian σ per axis on observed marker positions
  double scan_noise_mm = 0.3;    // Gaussian σ per axis on scan vertices
  int texture_size = 1024;
  int threads = 0;    // worker threads for scans and file writing; 0 = all cores
  bool scans = true;  // false: markers and truth only (faster, for tests that need no scans)
  MarkerLayoutOptions layout;     // where the markers are painted (lip and rigid-marker placement, counts)
  double weld_lips_mm = 0.0;      // scans: touching lips welded into one surface (ScanOptions::weld_lips_mm)
  // Harder set-ups (issue 13): the synthesized head motion's frequencies and its amplitude (angles and
  // translation) × these, and the face scaled about the head frame's origin (another head size).
  double head_motion_speed = 1.0, head_motion_scale = 1.0;
  double face_scale = 1.0;
  double scan_units_per_mm = 1.0;  // the scans' length unit: 0.001 = written in metres (build --scale)
  std::function<void(std::string_view)> progress;  // called with a line per step, when set
};

struct SampleStatistics {
  int frames = 0, markers = 0, lip_markers = 0, head_markers = 0;
  double always_fraction = 0, partly_fraction = 0, rarely_fraction = 0;  // rate = 1, [0.70, 0.95], < 0.5
  double other_fraction = 0;                                             // anything else
  double lip_share_of_missing = 0;   // missing entries on lip markers / all missing entries
  double missing_fraction = 0;       // missing entries / all entries
  double mouth_correlation = 0;      // mean corr(missing, mouth state) over not-always-seen lip markers
  double marker_noise_rms_mm = 0;    // per axis, observed entries vs truth
  double head_marker_max_motion_mm = 0;  // largest non-rigid motion of a HEAD marker in the head frame
  double head_rotation_noise_deg = 0;    // expected per-frame rotation error (RMS angle) of a HEAD-marker fit
  double head_max_angle_deg = 0, head_max_translation_mm = 0;
  std::vector<int> scan_vertex_counts;
  double scan_noise_rms_mm = 0;  // per axis, all scans, vs truth (after undoing the rigid transform)
};

struct SampleDataset {
  SynthOptions options;
  std::string capture_name;  // file stem of the capture
  FaceBasis face;
  MarkerLayout layout;
  CaptureTrack track;                 // T × S weights at rate_hz
  HeadMotion head;                    // T rigid poses: capture = R · head + t
  RowMatrixXf markers_head;           // T × 3N noise-free, head frame
  RowMatrixXf markers_capture;        // T × 3N noise-free, capture frame
  MarkerSequence markers;             // what the "stereo system" delivers: noisy, with missing markers
  OcclusionResult occlusion;
  SkinTexture texture;
  std::vector<SynthScan> scans;       // in sample_visemes() order
  std::vector<std::string> scan_descriptions;
  SampleStatistics stats;
};

// Resolves --capture: a bundled name or a file path. Throws dh::Error when neither exists.
std::filesystem::path capture_path(const SynthOptions& options);

SampleDataset synthesize_sample(const SynthOptions& options);
SampleStatistics measure_statistics(const SampleDataset& dataset);

// Writes DIR/markers.c3d, markers.trc, scans/<label>.ply + .png, truth/ (see sample_truth.h) and README.
// Every file atomically; DIR is created if needed.
void write_sample(const std::filesystem::path& dir, const SampleDataset& dataset);

// The README text (what each file is, seed, capture, counts, measured statistics).
std::string sample_readme(const SampleDataset& dataset);

}  // namespace dh
