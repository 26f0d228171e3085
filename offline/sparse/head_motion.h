// Head-motion compensation (paper §2, §3: "the points located on the top of the head are used to compensate
// for head motions"). The markers whose labels match a pattern (default ^HEAD) move rigidly with the skull;
// each frame is mapped into one head frame by the least-squares rigid transform (Umeyama 1991, without
// scale; Eigen::umeyama) that takes its visible rigid markers onto a reference configuration of them.
//
// The reference is built by generalised Procrustes analysis over a sample of frames: start from the frame
// that shows the most rigid markers, align, average, repeat. The head frame is anchored to that first
// frame's pose, so an aligned face sits where it sat in the capture at that frame (mm, capture axes).
//
// The per-frame fits are then smoothed over time (pose_smoothing.h): the head moves smoothly, the fit noise
// does not, and unsmoothed jitter (~0.1 deg per frame for 12 markers at 0.2 mm noise) would otherwise be
// learned by the PCA as extra modes.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/marker_sequence.h"

namespace dh {

struct HeadAlignmentOptions {
  int reference_frames = 2000;   // frames sampled (evenly) to build the reference
  int reference_iterations = 3;  // generalised-Procrustes rounds
  int threads = 0;               // 0 = std::thread::hardware_concurrency()
  // Temporal smoothing of the poses (pose_smoothing.h): local polynomial fit over ± this many frames;
  // 0 = off (per-frame fits as they are); < 0 = automatic, the window (4 … pose_smoothing_max frames) that
  // minimises the leave-one-out error of the rotation fit. A quartic over ±45 frames at 120 Hz passes head
  // motion at 1 Hz to 99.5 % and cuts per-frame rotation noise 5x.
  int pose_smoothing = -1;
  int pose_smoothing_degree = 4;
  int pose_smoothing_max = 64;
};

struct HeadAlignmentResult {
  std::vector<int> rigid_markers;     // marker indices that define the head (the ones actually used)
  Eigen::MatrixX3d reference;         // |rigid_markers| × 3, their configuration in the head frame (mm)
  std::vector<int> aligned_frames;    // input frame indices that were aligned, increasing
  std::vector<int> excluded_frames;   // input frame indices with fewer than 3 visible rigid markers
  int frames_without_markers = 0;     // among excluded_frames: frames where no marker at all is seen
  // Per aligned frame (same order as aligned_frames): head-frame position = rotation · capture + translation.
  std::vector<Eigen::Matrix3d> rotation;
  std::vector<Eigen::Vector3d> translation;
  // Per aligned frame: RMS distance of its rigid markers to the reference under its own least-squares rigid
  // fit (before smoothing): marker noise plus any non-rigid motion of the "rigid" markers.
  Eigen::VectorXd residual_rms;
  double residual_median_mm = 0;
  double residual_max_mm = 0;
  // What the smoothing changed (0 when off): angle between per-frame fit and smoothed rotation, and the shift
  // of the rigid markers' centroid.
  int pose_smoothing = 0;  // half window used (frames), 0 = not smoothed
  double smoothing_change_median_deg = 0, smoothing_change_max_deg = 0;
  double smoothing_change_median_mm = 0, smoothing_change_max_mm = 0;
  std::vector<std::string> warnings;  // rigid markers that could not be used, and why
};

// Indices of the markers whose label matches `pattern` (ECMAScript regex, std::regex_search).
// Throws dh::Error when the pattern is not a valid regex.
std::vector<int> match_rigid_markers(const std::vector<std::string>& labels, const std::string& pattern);

// Estimates the per-frame head pose from the markers `rigid` (indices into markers.labels).
// Throws dh::Error when fewer than 3 rigid markers are usable, when they are (nearly) collinear, or when no
// frame shows at least 3 of them.
HeadAlignmentResult estimate_head_motion(const MarkerSequence& markers, const std::vector<int>& rigid,
                                      const HeadAlignmentOptions& options = {});

// A capture already in the head frame (stabilised by whoever recorded it): every frame that shows a marker,
// "aligned" by the identity, and no rigid markers (rigid_markers and reference empty). What the sparse
// stage and the tracker use when head motion is not to be compensated: fitting poses to markers that do
// not move would only add the fit's noise.
HeadAlignmentResult identity_head_motion(const MarkerSequence& markers);

// The aligned frames only (head.aligned_frames, in order), markers `keep` only (indices, in order), every
// observed position mapped into the head frame; missing positions stay 0. The one copy of the T × 3N data
// the sparse stage makes.
MarkerSequence apply_head_motion(const MarkerSequence& markers, const HeadAlignmentResult& head,
                                 const std::vector<int>& keep, int threads = 0);

// Rotation angle of R (3×3 orthonormal) in degrees: the error measure the tests use.
double rotation_angle_deg(const Eigen::Matrix3d& rotation);

}  // namespace dh
