// Fit of the sparse model to one scan (paper §4.2):
//
//   min over T, α of  distance( T⁻¹(X̄ + Σ_k α_k u_k), scan )
//
// written here with T mapping the head frame into the scan's coordinates, y = s·R·x + t (s = 1 unless
// the scan's units differ). Energy per iteration (point-to-plane, Gauss–Newton):
//
//   E = Σ_i w_i (n_i · (y_i − c_i) / s)²  +  λ Σ_k (α_k / σ_k)²        (mm²)
//
// c_i = closest point of the scan to marker i, n_i the scan normal there, w_i ∈ {0,1} trimmed: markers
// whose closest point lies on the rim of a hole or of the scanned area, or farther than a robust threshold
// (a multiple of the median distance), do not pull. The σ_k prior keeps α in the range the capture saw
// (weak: scanned visemes lie far out, up to ~12σ_k on the sample).
// Fully automatic, in three stages:
//  1. coarse: centroids and principal axes, all 24 axis-aligned rotations (the "candidate flips"), each
//     refined by a few rigid trimmed ICP steps on a marker subsample; the best three on all markers. Stages
//     2–3 run from the best; when that fit fails, from the next (a viseme far from the mean can rank a
//     wrong pose first at α = 0).
//  2. pose: rigid trimmed point-to-plane ICP where marker i pulls with its rigidity ρ_i = 1/(1 + (m_i/τ)²),
//     m_i its RMS motion over the capture (from σ_k, u_k): the HEAD markers and the still parts of the face
//     fix T. With α = 0 the moving markers would pull the pose along — a rounded vowel's lips sit 10 mm
//     and more off the mean, and the pose traded against α by 3–7° on the sample.
//  3. shape: α with T fixed (optionally refined), from several starts, ranked by a truncated energy.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "common/sparse_model.h"
#include "dense/closest_point.h"

namespace dh {

// A fit's transform and coefficients (head frame → scan: y = s R x + t), to start another fit from.
struct ScanPose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1.0;
  Eigen::VectorXd alpha;  // q
};

struct ScanFitOptions {
  bool estimate_scale = false;       // also fit a uniform scale s (scanner units ≠ mm)
  int coarse_iterations = 6;         // rigid ICP steps per coarse candidate
  double coarse_keep_fraction = 0.8; // coarse score = RMS of this fraction of nearest markers
  // Pose from the rigid part of the face: marker i pulls on the pose with ρ_i = 1/(1 + (m_i/τ)²), m_i its RMS
  // motion over the capture (from σ_k and u_k), τ this (mm); α is fitted on all markers.
  double rigid_motion_mm = 0.2;
  int pose_iterations = 30;          // rigid, ρ-weighted steps before α is fitted
  bool refine_pose = false;          // also move the pose (ρ-weighted) while α is fitted
  int max_iterations = 80;           // full fit (pose/α alternations)
  double point_to_point_weight = 0.05;  // η: share of point-to-point next to point-to-plane (0.3+ with scale)
  double prior_weight = 0.01;        // λ (mm²): weak — scanned visemes lie up to ~12σ_k out (sample)
  double trim_factor = 3.0;          // inlier when distance < trim_factor × median distance …
  double min_inlier_distance = 1.0;  // … but never below this (mm)
  double max_inlier_distance = 8.0;  // … nor above this (mm)
  double step_tolerance = 1e-6;      // stop when rotation (rad), translation (mm), α/σ steps are all below
  double max_rms = 1.0;              // a fit with a larger inlier RMS (mm) has failed (sample: ≤ 0.4)
  double min_inlier_fraction = 0.5;  // … or with fewer inliers
  std::vector<int> markers;          // markers that take part (empty = all)
  bool multi_start = true;           // full fit from α = 0 and ±1.5σ_k per mode, best energy wins
  std::vector<Eigen::VectorXd> alpha_starts;  // explicit starts instead (q each)
  int start_modes = 3;               // starts ±start_sigmas·σ_k along this many leading modes
  double start_sigmas = 1.5;
  double energy_cap_mm = 3.0;        // starts are ranked by Σ min(d_i, cap)² + prior (off-surface = cap)
  int start_iterations = 6;          // iterations each start gets before the best is run to the end
  double scale_damping = 1e3;        // mm² per (δ log s)², a trust region on the scale step
  bool fallback_rotations = true;    // a failed fit starts again from the wider rotation set (stage 1)
  // Start from this pose instead of stage 1 (and its α instead of the α starts): a refit of a fit that is
  // already in the right basin. Its scale is the unit distances are measured in.
  std::optional<ScanPose> initial;
};

struct ScanFitResult {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // head frame → scan: y = s R x + t
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();    // scan units
  double scale = 1.0;
  Eigen::VectorXd alpha;         // q, sparse coefficients of this scan
  double rms = 0;                // inlier point-to-surface RMS, mm (head frame)
  double inlier_fraction = 0;    // of the markers taking part
  double energy = 0;             // objective the α starts are ranked by: Σ min(d_i², cap²) + λ Σ (α_k/σ_k)², mm²
  int iterations = 0;            // full-fit iterations (pose/α alternations)
  int pose_iterations = 0;       // rigid ρ-weighted steps before
  int candidate = -1;            // which coarse rotation won (0..23)
  double coarse_score = 0;       // its trimmed RMS (mm)
  int coarse_tries = 1;          // coarse candidates fitted from (the next only when a fit fails)
  bool ok = false;               // rms ≤ max_rms and inlier_fraction ≥ min_inlier_fraction
  std::string stop_reason;       // "converged (step below tolerance)", "iteration cap", …
  std::vector<double> rms_history;  // per full-fit iteration
  std::vector<std::uint8_t> inlier;  // N, per marker (0 for markers not taking part)

  // Scan point → head frame (mm).
  Eigen::Vector3d to_head(const Eigen::Vector3d& y) const { return rotation.transpose() * (y - translation) / scale; }
};

ScanFitResult fit_sparse_model_to_scan(const SparseModel& model, const MeshSurface& scan,
                                       const ScanFitOptions& options = {});

}  // namespace dh
