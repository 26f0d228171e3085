// CaptureTrack: a real Live Link Face capture (ARKit weights at ~30 fps) turned into what drives the
// sample face: per-frame ICT shape weights and head motion at 120 Hz.
//
// Index: read_live_link_csv (CSV -> samples) · resample_capture (-> 120 Hz weights) ·
//        synthesize_head_motion (-> per-frame rigid head pose).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/marker_sequence.h"

namespace dh {

// The rows of a Live Link Face CSV, reduced to the channels that have an ICT shape.
struct LiveLinkCapture {
  std::string name;                 // file stem, e.g. "apfel"
  std::vector<std::string> shapes;  // S ICT names, the column order of `weights`
  std::vector<double> times;        // R row times (s) from `Timecode` (HH:MM:SS:FF.fff, FF at 60 Hz)
  Eigen::MatrixXf weights;          // R × S in [0, 1]; NaN where the row has no value (tracking lost)
  Eigen::MatrixXf head;             // R × 3 HeadYaw, HeadPitch, HeadRoll as stored; NaN where empty
  int empty_rows = 0;               // rows with no weights at all (BlendShapeCount 0 / fields empty)
  std::vector<std::string> unmatched_shapes;  // ICT shapes with no column in the file (weight 0)
};

// ARKit column name of an ICT shape: "mouthSmile_L" -> "MouthSmileLeft", "jawOpen" -> "JawOpen".
std::string arkit_name(const std::string& ict_shape);

// Reads the CSV; columns are found by header name (ARKit names not in `ict_shapes` are ignored). Rows
// that are short or have empty fields count as missing for those channels. Throws dh::Error naming the
// file, the line and what was expected (no header, no Timecode column, a non-number, times going back).
LiveLinkCapture read_live_link_csv(const std::filesystem::path& path, const std::vector<std::string>& ict_shapes);

struct ResampleOptions {
  double rate_hz = 120.0;
  int repeat = 1;   // play the capture this many times (forward, backward, forward, …: continuous)
  int frames = 0;   // > 0: exactly this many frames instead (extended the same way, or cut)
};

struct CaptureTrack {
  double rate_hz = 120.0;
  std::vector<std::string> shapes;  // S
  RowMatrixXf weights;              // T × S, in [0, 1]
  Eigen::MatrixXf head_angles;      // T × 3 (yaw, pitch, roll) as stored in the capture, resampled
  double source_duration_s = 0;     // the capture's length
  int source_rows = 0, source_empty_rows = 0;
  int frame_count() const { return static_cast<int>(weights.rows()); }
};

// Per channel, a cubic Hermite spline through the valid samples (Catmull-Rom tangents on the non-uniform
// times, so gaps left by empty rows are bridged smoothly), evaluated at t0 + j / rate_hz, clamped to
// [0, 1]. Beyond the capture's end the time runs back and forth (ping-pong), which keeps it continuous.
CaptureTrack resample_capture(const LiveLinkCapture& capture, const ResampleOptions& options);

// Rigid head pose per frame: capture = rotation · head + translation (mm).
struct HeadMotion {
  std::vector<Eigen::Matrix3d> rotation;     // T
  std::vector<Eigen::Vector3d> translation;  // T, mm
  bool from_capture = false;                 // angles taken from HeadYaw/Pitch/Roll, else synthesized
  double max_angle_deg = 0;                  // largest |yaw|, |pitch|, |roll| reached
  double max_translation_mm = 0;             // largest |translation − mean|
  Eigen::VectorXd yaw_rad;                   // T, the yaw used (the occlusion model reads it)
};

struct HeadMotionOptions {
  std::uint64_t seed = 1;
  // Synthesized motion (the bundled captures' head angles are all 0): RMS angles (deg) and translation (mm)
  // of smooth random motion (a few sinusoids per axis, 0.03–0.4 Hz) plus a small nod with the jaw.
  double yaw_rms_deg = 4.0, pitch_rms_deg = 2.5, roll_rms_deg = 1.5;
  Eigen::Vector3d translation_rms_mm{5.0, 3.0, 4.0};
  double speed = 1.0;  // the sinusoids' frequencies × this (a faster-moving head)
  // When the capture has head angles (any |value| > 1e-4), they are used (radians, as Live Link stores
  // them), scaled down if needed so no angle exceeds this.
  double max_capture_angle_deg = 20.0;
  // Rotation pivot, roughly the top of the neck in the ICT head frame (mm), and where the head sits in
  // the capture volume.
  Eigen::Vector3d pivot_mm{0.0, -100.0, 0.0};
  Eigen::Vector3d placement_mm{20.0, -35.0, 50.0};
};

HeadMotion synthesize_head_motion(const CaptureTrack& track, const HeadMotionOptions& options);

}  // namespace dh
