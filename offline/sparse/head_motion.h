// Head-motion compensation (paper §2, §3: "the points located on the top of the head are used to compensate
// for head motions"). The markers whose labels match a pattern (default ^HEAD) move rigidly with the skull;
// each frame is mapped into one head frame by the least-squares rigid transform (Umeyama 1991, without
// scale; Eigen::umeyama) that takes its visible rigid markers onto a reference configuration of them.
//
// The reference is built by generalised Procrustes analysis over a sample of frames: start from the frame
// that shows the most rigid markers, align, average, repeat. The head frame is anchored to that first
// frame's pose, so an aligned face sits where it sat in the capture at that frame (mm, capture axes).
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
  Eigen::VectorXd residual_rms;       // per aligned frame: RMS distance of its rigid markers to the reference
  double residual_median_mm = 0;
  double residual_max_mm = 0;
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

// The aligned frames only (head.aligned_frames, in order), markers `keep` only (indices, in order), every
// observed position mapped into the head frame; missing positions stay 0. The one copy of the T × 3N data
// the sparse stage makes.
MarkerSequence apply_head_motion(const MarkerSequence& markers, const HeadAlignmentResult& head,
                                 const std::vector<int>& keep, int threads = 0);

// Rotation angle of R (3×3 orthonormal) in degrees: the error measure the tests use.
double rotation_angle_deg(const Eigen::Matrix3d& rotation);

}  // namespace dh
