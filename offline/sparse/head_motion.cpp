// Head-motion compensation: per-frame rigid fit of the visible head markers onto a reference (Umeyama
// 1991, "Least-squares estimation of transformation parameters between two point patterns", without
// scale), with the reference from generalised Procrustes analysis. See head_motion.h.
#include "sparse/head_motion.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <regex>

#include "common/dense_decompositions.h"
#include "common/error.h"
#include "common/huge_pages.h"
#include "common/parallel_for.h"
#include "sparse/pose_smoothing.h"

namespace dh {
namespace {

using Points = Eigen::Matrix<double, 3, Eigen::Dynamic>;

struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

// Least-squares rigid transform taking src onto dst (3 × k, k >= 3).
Pose fit_rigid(const Points& src, const Points& dst) {
  const Eigen::Matrix4d m = rigid_procrustes(src, dst);
  Pose pose;
  pose.rotation = m.topLeftCorner<3, 3>();
  pose.translation = m.topRightCorner<3, 1>();
  return pose;
}

// Visible rigid markers of one frame: their slots in `rigid` and their capture positions.
int gather_visible(const MarkerSequence& markers, const std::vector<int>& rigid, int frame,
                   std::vector<int>& slots, Points& points) {
  slots.clear();
  for (int s = 0; s < static_cast<int>(rigid.size()); ++s)
    if (markers.is_observed(frame, rigid[s])) slots.push_back(s);
  points.resize(3, static_cast<Eigen::Index>(slots.size()));
  for (size_t k = 0; k < slots.size(); ++k)
    points.col(static_cast<Eigen::Index>(k)) = markers.position(frame, rigid[slots[k]]).cast<double>();
  return static_cast<int>(slots.size());
}

// Up to `count` indices from `candidates`, evenly spread, in order.
std::vector<int> spread_sample(const std::vector<int>& candidates, int count) {
  if (static_cast<int>(candidates.size()) <= count) return candidates;
  std::vector<int> sample;
  sample.reserve(count);
  for (int k = 0; k < count; ++k)
    sample.push_back(candidates[static_cast<size_t>(static_cast<long long>(k) * candidates.size() / count)]);
  return sample;
}

std::string label_list(const std::vector<std::string>& labels, const std::vector<int>& indices) {
  std::string out;
  for (size_t k = 0; k < indices.size(); ++k) out += (k ? ", " : "") + labels[indices[k]];
  return out;
}

// The rigid markers' reference configuration to start from: the anchor frame's markers where it shows them,
// the others placed from the sample frames that also show >= 3 of those. Markers that cannot be placed
// are dropped from `rigid` (warning). Returns one column per marker left.
Points initial_reference(const MarkerSequence& markers, std::vector<int>& rigid, int anchor,
                         const std::vector<int>& sample, std::vector<std::string>& warnings) {
  const int r = static_cast<int>(rigid.size());
  Points reference = Points::Zero(3, r);
  std::vector<char> known(r, 0);
  for (int s = 0; s < r; ++s)
    if (markers.is_observed(anchor, rigid[s])) {
      reference.col(s) = markers.position(anchor, rigid[s]).cast<double>();
      known[s] = 1;
    }
  std::vector<int> slots;
  Points points;
  for (int s = 0; s < r; ++s) {
    if (known[s]) continue;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    for (int t : sample) {
      if (!markers.is_observed(t, rigid[s])) continue;
      gather_visible(markers, rigid, t, slots, points);
      std::vector<int> use;
      for (size_t k = 0; k < slots.size(); ++k)
        if (known[slots[k]]) use.push_back(static_cast<int>(k));
      if (use.size() < 3) continue;
      Points src(3, use.size()), dst(3, use.size());
      for (size_t k = 0; k < use.size(); ++k) {
        src.col(k) = points.col(use[k]);
        dst.col(k) = reference.col(slots[use[k]]);
      }
      const Pose pose = fit_rigid(src, dst);
      sum += pose.rotation * markers.position(t, rigid[s]).cast<double>() + pose.translation;
      ++count;
    }
    if (count > 0) {
      reference.col(s) = sum / count;
      known[s] = 2;  // placed, but only after all anchor-frame markers
    }
  }
  {
    std::vector<int> used;
    std::vector<int> dropped;
    for (int s = 0; s < r; ++s) (known[s] ? used : dropped).push_back(s);
    for (int s : dropped)
      warnings.push_back("rigid marker " + markers.labels[rigid[s]] +
                         " is never seen together with 3 other rigid markers; not used");
    Points kept(3, used.size());
    std::vector<int> kept_markers;
    for (size_t k = 0; k < used.size(); ++k) {
      kept.col(k) = reference.col(used[k]);
      kept_markers.push_back(rigid[used[k]]);
    }
    reference = kept;
    rigid = kept_markers;
  }
  return reference;
}

// Generalised Procrustes over the sample: align it to the reference, average per marker, re-anchor to the
// starting reference's pose; `iterations` rounds.
Points procrustes_reference(const MarkerSequence& markers, const std::vector<int>& rigid,
                            const std::vector<int>& sample, Points reference, int iterations) {
  std::vector<int> slots;
  Points points;
  const Points anchor_reference = reference;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    Points sum = Points::Zero(3, reference.cols());
    Eigen::VectorXd count = Eigen::VectorXd::Zero(reference.cols());
    for (int t : sample) {
      if (gather_visible(markers, rigid, t, slots, points) < 3) continue;
      Points dst(3, slots.size());
      for (size_t k = 0; k < slots.size(); ++k) dst.col(k) = reference.col(slots[k]);
      const Pose pose = fit_rigid(points, dst);
      for (size_t k = 0; k < slots.size(); ++k) {
        sum.col(slots[k]) += pose.rotation * points.col(k) + pose.translation;
        count(slots[k]) += 1;
      }
    }
    Points mean = reference;
    for (Eigen::Index s = 0; s < mean.cols(); ++s)
      if (count(s) > 0) mean.col(s) = sum.col(s) / count(s);
    const Pose back = fit_rigid(mean, anchor_reference);
    reference = (back.rotation * mean).colwise() + back.translation;
  }
  return reference;
}

// Every frame's least-squares rigid fit of its visible rigid markers onto the reference (>= 3 of them).
struct FramePoses {
  std::vector<Pose> pose;
  std::vector<double> residual;  // RMS rigid-fit residual (mm)
  std::vector<char> ok;          // aligned
};

FramePoses align_frames(const MarkerSequence& markers, const std::vector<int>& rigid, const Points& reference,
                        int threads) {
  const int frames = markers.frame_count();
  FramePoses out{std::vector<Pose>(frames), std::vector<double>(frames, 0.0), std::vector<char>(frames, 0)};
  constexpr int kChunks = 16;
  parallel_for(kChunks, threads, [&](int chunk) {
    const auto [begin, end] = chunk_range(frames, kChunks, chunk);
    std::vector<int> local_slots;
    Points local_points, dst;
    for (int t = begin; t < end; ++t) {
      const int k = gather_visible(markers, rigid, t, local_slots, local_points);
      if (k < 3) continue;
      dst.resize(3, k);
      for (int j = 0; j < k; ++j) dst.col(j) = reference.col(local_slots[j]);
      out.pose[t] = fit_rigid(local_points, dst);
      const Points moved = (out.pose[t].rotation * local_points).colwise() + out.pose[t].translation;
      out.residual[t] = std::sqrt((moved - dst).colwise().squaredNorm().mean());
      out.ok[t] = 1;
    }
  });
  return out;
}

// The poses smoothed over time (pose_smoothing.h), about the rigid markers' centre.
void smooth_poses(const HeadAlignmentOptions& options, const std::vector<double>& weight,
                  const Points& reference, HeadAlignmentResult& result) {
  PoseSmoothingOptions smoothing;
  smoothing.half_window = options.pose_smoothing;
  smoothing.degree = options.pose_smoothing_degree;
  smoothing.max_half_window = options.pose_smoothing_max;
  const Eigen::Vector3d centre = reference.rowwise().mean();
  PoseSmoothingResult smoothed = smooth_rigid_poses(
      result.aligned_frames, result.rotation, result.translation, weight, centre, smoothing, options.threads);
  result.rotation = std::move(smoothed.rotation);
  result.translation = std::move(smoothed.translation);
  result.pose_smoothing = smoothed.half_window;
  result.smoothing_change_median_deg = smoothed.change_median_deg;
  result.smoothing_change_max_deg = smoothed.change_max_deg;
  result.smoothing_change_median_mm = smoothed.change_median_mm;
  result.smoothing_change_max_mm = smoothed.change_max_mm;
}

// Per aligned frame its rigid-fit residual, and their median and maximum.
void residual_summary(const std::vector<double>& residual, HeadAlignmentResult& result) {
  result.residual_rms.resize(static_cast<Eigen::Index>(result.aligned_frames.size()));
  for (size_t k = 0; k < result.aligned_frames.size(); ++k)
    result.residual_rms(static_cast<Eigen::Index>(k)) = residual[result.aligned_frames[k]];
  if (result.residual_rms.size() > 0) {
    std::vector<double> sorted(result.residual_rms.data(), result.residual_rms.data() + result.residual_rms.size());
    const size_t mid = sorted.size() / 2;
    std::nth_element(sorted.begin(), sorted.begin() + mid, sorted.end());
    double median = sorted[mid];
    if (sorted.size() % 2 == 0) median = 0.5 * (median + *std::max_element(sorted.begin(), sorted.begin() + mid));
    result.residual_median_mm = median;
    result.residual_max_mm = result.residual_rms.maxCoeff();
  }
}

}  // namespace

std::vector<int> match_rigid_markers(const std::vector<std::string>& labels, const std::string& pattern) {
  std::regex re;
  try {
    re = std::regex(pattern, std::regex::ECMAScript);
  } catch (const std::regex_error& e) {
    throw OptionError("rigid_pattern", "the rigid-marker pattern '" + pattern +
                                           "' is not a valid regular expression (" + e.what() + ")");
  }
  std::vector<int> matched;
  for (int i = 0; i < static_cast<int>(labels.size()); ++i)
    if (std::regex_search(labels[i], re)) matched.push_back(i);
  return matched;
}

double rotation_angle_deg(const Eigen::Matrix3d& rotation) {
  // Through the quaternion (2·atan2), accurate for the tiny angles the tests measure, unlike acos(trace).
  return Eigen::AngleAxisd(Eigen::Quaterniond(rotation).normalized()).angle() * 180.0 / M_PI;
}

HeadAlignmentResult estimate_head_motion(const MarkerSequence& markers, const std::vector<int>& rigid_in,
                                         const HeadAlignmentOptions& options) {
  const int frames = markers.frame_count();
  HeadAlignmentResult result;

  // Rigid markers never seen cannot define anything.
  std::vector<int> rigid;
  for (int m : rigid_in) {
    bool seen = false;
    for (int t = 0; t < frames && !seen; ++t) seen = markers.is_observed(t, m);
    if (seen)
      rigid.push_back(m);
    else
      result.warnings.push_back("rigid marker " + markers.labels[m] + " is never observed; not used");
  }
  if (rigid.size() < 3)
    throw Error("head-motion compensation needs at least 3 observed rigid markers, found " +
                std::to_string(rigid.size()) +
                (rigid_in.empty() ? "" : " (" + label_list(markers.labels, rigid_in) + ")"));

  // Frame that shows the most rigid markers: it anchors the head frame.
  std::vector<int> visible_count(frames, 0);
  for (int t = 0; t < frames; ++t)
    for (int m : rigid) visible_count[t] += markers.is_observed(t, m) ? 1 : 0;
  const int anchor =
      static_cast<int>(std::max_element(visible_count.begin(), visible_count.end()) - visible_count.begin());
  if (frames == 0 || visible_count[anchor] < 3)
    throw Error("no frame shows at least 3 of the rigid markers (" + label_list(markers.labels, rigid) +
                "): the head cannot be aligned");
  std::vector<int> alignable;
  for (int t = 0; t < frames; ++t)
    if (visible_count[t] >= 3) alignable.push_back(t);
  const std::vector<int> sample = spread_sample(alignable, std::max(1, options.reference_frames));

  // Initial reference, then generalised Procrustes over the sample.
  Points reference = initial_reference(markers, rigid, anchor, sample, result.warnings);
  if (rigid.size() < 3)
    throw Error("head-motion compensation needs at least 3 usable rigid markers, found " +
                std::to_string(rigid.size()));
  {
    // Nearly collinear markers leave the rotation about their line undetermined.
    const Points centred = reference.colwise() - reference.rowwise().mean();
    const Eigen::VectorXd s = singular_values(centred);
    if (!(s(1) > 1e-3 * s(0)))
      throw Error("the rigid markers (" + label_list(markers.labels, rigid) +
                  ") are collinear: they cannot fix the head's rotation");
  }

  reference = procrustes_reference(markers, rigid, sample, reference, options.reference_iterations);
  result.rigid_markers = rigid;
  result.reference = reference.transpose();

  const FramePoses fits = align_frames(markers, rigid, reference, options.threads);
  std::vector<double> weight;
  for (int t = 0; t < frames; ++t) {
    if (fits.ok[t]) {
      result.aligned_frames.push_back(t);
      result.rotation.push_back(fits.pose[t].rotation);
      result.translation.push_back(fits.pose[t].translation);
      weight.push_back(visible_count[t]);  // a fit of k markers has noise variance ~ 1/k
    } else {
      result.excluded_frames.push_back(t);
      bool any = false;
      for (int m = 0; m < markers.marker_count() && !any; ++m) any = markers.is_observed(t, m);
      if (!any) ++result.frames_without_markers;
    }
  }
  if (options.pose_smoothing != 0) smooth_poses(options, weight, reference, result);
  residual_summary(fits.residual, result);
  return result;
}

HeadAlignmentResult identity_head_motion(const MarkerSequence& markers) {
  HeadAlignmentResult head;
  head.reference.resize(0, 3);
  for (int t = 0; t < markers.frame_count(); ++t) {
    if (markers.observed.row(t).any()) {
      head.aligned_frames.push_back(t);
      head.rotation.push_back(Eigen::Matrix3d::Identity());
      head.translation.push_back(Eigen::Vector3d::Zero());
    } else {
      head.excluded_frames.push_back(t);
      ++head.frames_without_markers;
    }
  }
  head.residual_rms = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(head.aligned_frames.size()));
  return head;
}

MarkerSequence apply_head_motion(const MarkerSequence& markers, const HeadAlignmentResult& head,
                                 const std::vector<int>& keep, int threads) {
  std::vector<std::string> labels;
  labels.reserve(keep.size());
  for (int m : keep) labels.push_back(markers.labels[m]);
  const int frames = static_cast<int>(head.aligned_frames.size());
  const int n = static_cast<int>(keep.size());
  MarkerSequence out;
  out.labels = std::move(labels);
  out.rate_hz = markers.rate_hz;
  out.positions.resize(frames, 3 * n);  // every entry written below (no separate zero fill)
  out.observed.resize(frames, n);
  advise_huge_pages(out.positions.data(), sizeof(float) * static_cast<std::size_t>(out.positions.size()));
  advise_huge_pages(out.observed.data(), static_cast<std::size_t>(out.observed.size()));
  constexpr int kChunks = 16;
  parallel_for(kChunks, threads, [&](int chunk) {
    const auto [begin, end] = chunk_range(frames, kChunks, chunk);
    for (int k = begin; k < end; ++k) {
      const int t = head.aligned_frames[k];
      const Eigen::Matrix3d& rot = head.rotation[k];
      const Eigen::Vector3d& tr = head.translation[k];
      const float* src = markers.positions.row(t).data();
      const std::uint8_t* seen = markers.observed.row(t).data();
      float* dst = out.positions.row(k).data();
      std::uint8_t* dst_seen = out.observed.row(k).data();
      for (int j = 0; j < n; ++j) {
        const int m = keep[j];
        dst_seen[j] = seen[m] ? 1 : 0;
        if (seen[m]) {
          const Eigen::Vector3d p(src[3 * m], src[3 * m + 1], src[3 * m + 2]);
          const Eigen::Vector3d q = rot * p + tr;
          dst[3 * j] = static_cast<float>(q.x());
          dst[3 * j + 1] = static_cast<float>(q.y());
          dst[3 * j + 2] = static_cast<float>(q.z());
        } else {
          dst[3 * j] = dst[3 * j + 1] = dst[3 * j + 2] = 0.0f;
        }
      }
    }
  });
  return out;
}

}  // namespace dh
