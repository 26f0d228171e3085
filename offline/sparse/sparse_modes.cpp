// The sparse stage pipeline: see sparse_modes.h.
#include "sparse/sparse_modes.h"

#include <algorithm>
#include <chrono>

#include "common/error.h"
#include "common/timing.h"
#include "sparse/model_head_motion.h"

namespace dh {

namespace {

void say(const SparseModesOptions& options, const std::string& line) {
  if (options.progress) options.progress(line);
}

// The markers that move with the skull (options.rigid_pattern), at least 3.
std::vector<int> rigid_markers_of(const MarkerSequence& markers, const SparseModesOptions& options) {
  const std::vector<int> rigid = match_rigid_markers(markers.labels, options.rigid_pattern);
  if (rigid.size() < 3)
    throw OptionError("rigid_pattern",
                      "the rigid-marker pattern '" + options.rigid_pattern + "' matches " +
                          std::to_string(rigid.size()) + " of the " + std::to_string(markers.marker_count()) +
                          " markers; at least 3 rigid (head) markers are needed to compensate "
                          "head motion");
  return rigid;
}

// The frames to use: aligned (out.head) and showing at least one face (non-rigid) marker; fills the frame
// bookkeeping of `out` and returns the per-frame transforms of those frames.
HeadAlignmentResult frames_to_use(const MarkerSequence& markers, const std::vector<int>& rigid,
                                  const SparseModesOptions& options, SparseModesResult& out) {
  const int T = markers.frame_count();
  const int N = markers.marker_count();
  const auto say = [&](const std::string& line) { dh::say(options, line); };
  std::vector<char> is_rigid(N, 0);
  for (int m : rigid) is_rigid[m] = 1;
  const bool has_face_markers = static_cast<int>(rigid.size()) < N;
  HeadAlignmentResult used_head = out.head;  // the per-frame transforms of the frames actually used
  if (has_face_markers) {
    used_head.aligned_frames.clear();
    used_head.rotation.clear();
    used_head.translation.clear();
    for (size_t k = 0; k < out.head.aligned_frames.size(); ++k) {
      const int t = out.head.aligned_frames[k];
      bool face = false;
      for (int m = 0; m < N && !face; ++m) face = !is_rigid[m] && markers.is_observed(t, m);
      if (face) {
        used_head.aligned_frames.push_back(t);
        used_head.rotation.push_back(out.head.rotation[k]);
        used_head.translation.push_back(out.head.translation[k]);
      } else {
        ++out.frames_only_rigid;
      }
    }
  }
  out.frames_without_markers = out.head.frames_without_markers;
  out.pca_frames = used_head.aligned_frames;
  {
    std::vector<char> used(T, 0);
    for (int t : out.pca_frames) used[t] = 1;
    for (int t = 0; t < T; ++t)
      if (!used[t]) out.excluded_frames.push_back(t);
  }
  const int not_alignable = static_cast<int>(out.head.excluded_frames.size());
  say(std::to_string(out.head.aligned_frames.size()) + " of " + std::to_string(T) +
      " frames aligned; rigid-fit residual median " + std::to_string(out.head.residual_median_mm) +
      " mm, max " + std::to_string(out.head.residual_max_mm) + " mm");
  if (out.head.pose_smoothing > 0)
    say("pose smoothing over ±" + std::to_string(out.head.pose_smoothing) + " frames" +
        (options.head.pose_smoothing < 0 ? " (chosen by cross-validation)" : "") +
        ": rotations moved by median " + std::to_string(out.head.smoothing_change_median_deg) + " deg, max " +
        std::to_string(out.head.smoothing_change_max_deg) + " deg");
  if (not_alignable > 0 && rigid.empty()) {  // not compensated: only frames that show nothing are left out
    const std::string w = "excluded " + std::to_string(not_alignable) + " of " + std::to_string(T) +
                          " frames with no marker observed";
    out.warnings.push_back(w);
    say(w);
  } else if (not_alignable > 0) {
    std::string w = "excluded " + std::to_string(not_alignable) + " of " + std::to_string(T) +
                    " frames with fewer than 3 of the " + std::to_string(out.head.rigid_markers.size()) +
                    " rigid markers visible (they cannot be aligned)";
    if (out.frames_without_markers > 0)
      w += "; " + std::to_string(out.frames_without_markers) + " of them have no marker observed at all";
    out.warnings.push_back(w);
    say(w);
  }
  if (out.frames_only_rigid > 0) {
    const std::string w = "excluded " + std::to_string(out.frames_only_rigid) +
                          " frames in which only rigid markers are observed (no face marker)";
    out.warnings.push_back(w);
    say(w);
  }
  if (out.pca_frames.size() < 2)
    throw Error("only " + std::to_string(out.pca_frames.size()) + " of " + std::to_string(T) +
                " frames can be aligned and show face markers; at least 2 are needed");
  return used_head;
}

// Markers never observed in the frames used: named (warning) and dropped; the others are out.kept_markers.
void drop_unseen_markers(const MarkerSequence& markers, const SparseModesOptions& options,
                         SparseModesResult& out) {
  const int N = markers.marker_count();
  const auto say = [&](const std::string& line) { dh::say(options, line); };
  std::vector<int> seen(N, 0);
  for (int t : out.pca_frames)
    for (int m = 0; m < N; ++m) seen[m] += markers.is_observed(t, m) ? 1 : 0;
  for (int m = 0; m < N; ++m) {
    if (seen[m] > 0) {
      out.kept_markers.push_back(m);
    } else {
      out.dropped_markers.push_back(markers.labels[m]);
      const std::string w = "marker " + markers.labels[m] + " is never observed" +
                            (out.excluded_frames.empty() ? "" : " in the usable frames") + "; dropped";
      out.warnings.push_back(w);
      say("warning: " + w);
    }
  }
}

// The SparseModel from the PCA (out.pca) over the kept markers; the rigid markers renumbered into them.
void fill_model(const MarkerSequence& markers, const MarkerSequence& aligned, SparseModesResult& out) {
  const int N = markers.marker_count();
  SparseModel& model = out.model;
  model.labels = aligned.labels;
  model.rate_hz = markers.rate_hz;
  model.mean = out.pca.mean;
  model.modes = out.pca.modes;
  model.sigma = out.pca.sigma;
  model.explained_variance = out.pca.explained_variance;
  std::vector<int> new_index(N, -1);
  for (size_t k = 0; k < out.kept_markers.size(); ++k) new_index[out.kept_markers[k]] = static_cast<int>(k);
  model.rigid_markers.clear();
  std::vector<int> reference_rows;
  for (size_t k = 0; k < out.head.rigid_markers.size(); ++k) {
    const int m = new_index[out.head.rigid_markers[k]];
    if (m < 0) continue;  // seen only in frames that were excluded: dropped above
    model.rigid_markers.push_back(m);
    reference_rows.push_back(static_cast<int>(k));
  }
  model.rigid_reference.resize(static_cast<Eigen::Index>(reference_rows.size()), 3);
  for (size_t k = 0; k < reference_rows.size(); ++k)
    model.rigid_reference.row(static_cast<Eigen::Index>(k)) = out.head.reference.row(reference_rows[k]);
  model.always_observed = out.pca.always_observed;
  model.observation_rate = out.pca.observation_rate;
}

// After the poses were refitted to every marker, the head frame is the model's: the rigid markers'
// reference configuration becomes where the model's mean puts them (the tracker and the tests align to it).
void rigid_reference_from_mean(SparseModesResult& out) {
  std::vector<int> model_index(out.kept_markers.empty() ? 0 : *std::max_element(out.kept_markers.begin(), out.kept_markers.end()) + 1, -1);
  for (size_t k = 0; k < out.kept_markers.size(); ++k) model_index[out.kept_markers[k]] = static_cast<int>(k);
  for (size_t k = 0; k < out.head.rigid_markers.size(); ++k) {
    const int m = out.head.rigid_markers[k];
    if (m < static_cast<int>(model_index.size()) && model_index[m] >= 0)
      out.head.reference.row(static_cast<Eigen::Index>(k)) = out.pca.mean.segment<3>(3 * model_index[m]).transpose();
  }
}

}  // namespace

SparseModesResult compute_sparse_modes(const MarkerSequence& markers, const SparseModesOptions& options) {
  if (options.reuse) return *options.reuse;
  const auto start = std::chrono::steady_clock::now();
  SparseModesResult out;
  const int T = markers.frame_count();
  const int N = markers.marker_count();
  out.input_frames = T;
  if (markers.positions.cols() != 3 * N || markers.observed.cols() != N || markers.observed.rows() != T)
    throw Error("marker sequence has inconsistent sizes: " + std::to_string(N) + " labels, positions " +
                std::to_string(markers.positions.rows()) + " × " + std::to_string(markers.positions.cols()) +
                ", observed " + std::to_string(markers.observed.rows()) + " × " +
                std::to_string(markers.observed.cols()));
  if (T == 0) throw Error("the marker sequence has no frames");

  // ---- Head motion (or none: a stabilised capture).
  std::vector<int> rigid;
  if (options.compensate_head_motion) {
    rigid = rigid_markers_of(markers, options);
    say(options, std::to_string(T) + " frames, " + std::to_string(N) + " markers; " +
                     std::to_string(rigid.size()) + " rigid markers match '" + options.rigid_pattern + "'");
    HeadAlignmentOptions head_options = options.head;
    head_options.threads = options.threads;
    out.head = estimate_head_motion(markers, rigid, head_options);
  } else {
    say(options, std::to_string(T) + " frames, " + std::to_string(N) +
                     " markers; head motion not compensated (the capture is taken as stabilised)");
    out.head = identity_head_motion(markers);
  }
  for (const auto& w : out.head.warnings) out.warnings.push_back(w);
  out.timings.head_s = seconds_since(start);

  // ---- Frames and markers to use, then the one aligned copy of the data.
  const auto align_start = std::chrono::steady_clock::now();
  HeadAlignmentResult used_head = frames_to_use(markers, rigid, options, out);
  drop_unseen_markers(markers, options, out);
  MarkerSequence aligned = apply_head_motion(markers, used_head, out.kept_markers, options.threads);
  out.timings.align_s = seconds_since(align_start);

  // ---- PCA with missing data.
  const auto pca_start = std::chrono::steady_clock::now();
  PcaMissingOptions pca_options = options;
  pca_options.labels = aligned.labels;
  out.pca = pca_with_missing(aligned.positions, aligned.observed, pca_options);
  out.timings.pca_s = seconds_since(pca_start);

  // ---- Head poses again from every marker, the modes as the face's deformation (model_head_motion.h).
  const int passes = options.model_pose_passes;
  for (int pass = 0; pass < passes && options.compensate_head_motion; ++pass) {
    ModelHeadMotionOptions model_options = options.model_pose;
    model_options.threads = options.threads;
    // Automatic smoothing of the refined poses = the window the rigid fits' poses were smoothed over (their
    // cross-validation's choice, or the user's). Cross-validated on the refined poses themselves it comes out
    // shorter (their errors are the model's, which change slowly with the face, not white fit noise) and the
    // modes worse: 5 forehead markers, 1.52x the oracle against 1.44x with the rigid fits' 64 frames; on the
    // 12-marker set-ups within 4 % either way (fast head motion 2.12 / 2.08x, face x 0.8 2.59 / 2.47x, x 1.1
    // 2.00 / 2.08x, x 1.2 1.89 / 1.97x, metres 2.13 / 2.18x).
    if (model_options.smoothing.half_window < 0) model_options.smoothing.half_window = out.head.pose_smoothing;
    const ModelHeadMotionResult refined =
        refine_head_motion_with_model(markers, used_head.aligned_frames, used_head.rotation, used_head.translation,
                                      out.kept_markers, out.pca.mean, out.pca.modes, out.pca.sigma, model_options);
    say(options, "head poses refined from every marker (pass " + std::to_string(pass + 1) + "): moved by median " +
                     std::to_string(refined.change_median_deg) + " deg, max " + std::to_string(refined.change_max_deg) + " deg");
    used_head.rotation = refined.rotation;
    used_head.translation = refined.translation;
    aligned = apply_head_motion(markers, used_head, out.kept_markers, options.threads);
    out.pca = pca_with_missing(aligned.positions, aligned.observed, pca_options);
  }
  if (passes > 0 && options.compensate_head_motion)
    rigid_reference_from_mean(out);
  for (const auto& w : out.pca.warnings) out.warnings.push_back(w);

  fill_model(markers, aligned, out);
  out.timings.total_s = seconds_since(start);
  return out;
}

}  // namespace dh
