#include "play_session.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/error.h"

namespace dh {

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

std::vector<PhonemeInterval> phoneme_runs(const Track& track) {
  std::vector<PhonemeInterval> runs;
  if (!track.has_phonemes() || track.frame_count() == 0) return runs;
  const double t0 = track.times[0];
  for (int i = 0; i < track.frame_count(); ++i) {
    const std::string& label = track.phonemes[size_t(i)];
    const double start = track.times[i] - t0;
    if (runs.empty() || runs.back().label != label) {
      if (!runs.empty()) runs.back().end = start;
      runs.push_back({start, start, label, 0});
    }
  }
  runs.back().end = track.times[track.frame_count() - 1] - t0;
  return runs;
}

PlaySession::PlaySession(const DenseModel& model)
    : model_(model), visemes_(model.visemes), manual_alpha_(size_t(model.mode_count()), 0.0f) {
  for (int k = 0; k < model.mode_count(); ++k) {
    ModeInfo m;
    m.name = k < int(model.mode_names.size()) ? model.mode_names[size_t(k)] : "mode" + std::to_string(k + 1);
    if (k < model.sigma.size() && model.sigma[k] > 0) m.sigma = model.sigma[k];
    if (k < model.explained_variance.size()) m.explained = model.explained_variance[k];
    for (const auto& [label, alpha] : model.visemes)
      if (k < alpha.size())
        m.range_sigmas = std::max(m.range_sigmas, std::ceil(std::abs(alpha[k]) / m.sigma));
    modes_.push_back(m);
  }
  subjects_ = camera_subjects(model);
}

void PlaySession::set_track(Track track, const std::string& what) {
  if (track.mode_count() != int(modes_.size()))
    throw Error(what + ": the track has " + std::to_string(track.mode_count()) + " coefficient column(s), the model " +
                std::to_string(modes_.size()) + " mode(s)");
  if (track.frame_count() < 2) throw Error(what + ": a track to play needs at least 2 frames");
  const double duration = track.times[track.frame_count() - 1] - track.times[0];
  strip_ = phoneme_runs(track);
  track_ = std::move(track);
  clock_.emplace(duration);
  manual_ = false;
  update_comparison();
}

void PlaySession::set_compare_track(Track track, const std::string& what) {
  if (track.mode_count() != int(modes_.size()))
    throw Error(what + ": the compared track has " + std::to_string(track.mode_count()) +
                " coefficient column(s), the model " + std::to_string(modes_.size()) + " mode(s)");
  if (track.frame_count() == 0) throw Error(what + ": the compared track has no frames");
  compare_ = std::move(track);
  update_comparison();
}

void PlaySession::update_comparison() {
  comparison_ = {};
  comparison_note_.clear();
  if (!track_ || !compare_) return;
  comparison_ = compare_tracks(model_.position_modes, *track_, *compare_);
  // The heat map's full scale (red) at the 90th percentile of each frame's largest difference, rounded up
  // to half a millimetre: a fixed 5 mm turned the lower face solid red for a track 150 ms late (22 mm).
  if (!comparison_.frame_max_mm.empty()) {
    std::vector<double> largest = comparison_.frame_max_mm;
    const auto at = largest.begin() + static_cast<long>(0.9 * static_cast<double>(largest.size() - 1));
    std::nth_element(largest.begin(), at, largest.end());
    view.heat_full_scale_mm = float(std::clamp(std::ceil(2 * *at) / 2, 0.5, 20.0));
  }
  // Past the shorter track's end its last frame stands, and the table ranks what follows against it.
  auto duration = [](const Track& t) { return t.times[t.frame_count() - 1] - t.times[0]; };
  const double a = duration(*track_), b = duration(*compare_);
  if (std::abs(a - b) > std::max(0.1, 0.05 * std::max(a, b))) {
    char note[200];
    std::snprintf(
        note, sizeof note,
        "the compared track lasts %.2f s, the track %.2f s: past the shorter one's end its last frame "
        "is compared",
        b, a);
    comparison_note_ = note;
  }
}

double PlaySession::current_difference_mm() const {
  if (!compare_) return 0.0;
  return max_vertex_difference(model_.position_modes, alpha(), compare_alpha());
}

std::string PlaySession::current_phoneme() const {
  if (!track_ || !track_->has_phonemes()) return "";
  return track_->phonemes[size_t(frame_at_or_before(*track_, track_->times[0] + clock_->time()))];
}

std::vector<float> PlaySession::alpha() const {
  if (manual_ || !track_) return manual_alpha_;
  const Eigen::VectorXf a = sample_track(*track_, track_->times[0] + clock_->time());
  return {a.data(), a.data() + a.size()};
}

std::vector<float> PlaySession::compare_alpha() const {
  if (!compare_ || compare_->frame_count() == 0) return {};
  const double t = clock_ ? clock_->time() : 0.0;
  const Eigen::VectorXf a = sample_track(*compare_, compare_->times[0] + t);
  return {a.data(), a.data() + a.size()};
}

void PlaySession::set_mode(int k, double sigmas) {
  if (k < 0 || k >= int(modes_.size())) throw Error("mode index " + std::to_string(k) + " out of range");
  if (!manual_) manual_alpha_ = alpha();  // start from what is on screen
  const ModeInfo& m = modes_[size_t(k)];
  manual_alpha_[size_t(k)] = float(std::clamp(sigmas, -m.range_sigmas, m.range_sigmas) * m.sigma);
  manual_ = true;
  if (clock_) clock_->pause();
}

double PlaySession::mode_sigmas(int k) const { return alpha().at(size_t(k)) / modes_.at(size_t(k)).sigma; }

void PlaySession::set_viseme(const std::string& label) {
  for (const auto& [name, a] : visemes_) {
    if (name != label) continue;
    for (size_t k = 0; k < manual_alpha_.size() && k < size_t(a.size()); ++k) manual_alpha_[k] = float(a[Eigen::Index(k)]);
    manual_ = true;
    if (clock_) clock_->pause();
    return;
  }
  std::vector<std::string> labels;
  for (const auto& v : visemes_) labels.push_back(v.first);
  throw Error("viseme '" + label + "' is not in the model (it has: " + (labels.empty() ? "none" : joined(labels)) + ")");
}

void PlaySession::reset_pose() {
  std::fill(manual_alpha_.begin(), manual_alpha_.end(), 0.0f);
  manual_ = true;
  if (clock_) clock_->pause();
}

int PlaySession::mode_index(const std::string& name) const {
  for (size_t k = 0; k < modes_.size(); ++k)
    if (modes_[k].name == name) return int(k);
  std::vector<std::string> names;
  for (const auto& m : modes_) names.push_back(m.name);
  throw Error("no mode named '" + name + "' (the model has: " + joined(names) + ")");
}

Camera PlaySession::camera(float aspect) const {
  CameraOptions options;
  options.view = view.preset;
  options.yaw_deg = view.yaw_deg;
  options.pitch_deg = view.pitch_deg;
  options.zoom = view.zoom;
  return model_camera(subjects_, aspect, options);
}

}  // namespace dh
