// PlaySession: what `densehead play` shows, apart from any window: the model's modes and visemes, the
// track being played and its transport (PlaybackClock), the pose from the sliders, the camera and the view
// toggles, and an optional second track to compare with. The UI, the script and the frame loop all read and
// change this one state.
//
// The pose on screen is the track at the clock's time, unless the user took the sliders (or a viseme
// button): then the manual pose holds (the track pauses) until play resumes the track.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "camera.h"
#include "common/dense_model.h"
#include "common/phoneme_timeline.h"
#include "playback_clock.h"
#include "track/track.h"
#include "track_comparison.h"

namespace dh {

struct ModeInfo {
  std::string name;
  double sigma = 1;      // standard deviation of α_k (the sliders' unit)
  double explained = 0;  // fraction of the sparse variance, 0..1 (0: unknown)
  // The slider's reach, ± this many σ: 3, or further where a viseme of the model lies (the scans' sustained
  // sounds reach past the capture's speech on the small modes: the sample's /u/ 15.5 σ).
  double range_sigmas = 3;
};

struct ViewState {
  CameraView preset = CameraView::front;
  float yaw_deg = 0, pitch_deg = 0, zoom = 1;  // orbit on top of the preset (mouse drag, wheel)
  bool texture = true, wireframe = false, markers = false;
  bool ui = true;  // the panels (off: the face alone, e.g. for recording a demo)
  // With a compared track: colour the face by the distance between the two poses (heat map, mm), and
  // which of the two is shaped (false: the reference, true: the compared one).
  bool heat_map = true, show_compared = false;
  float heat_full_scale_mm = 5.0f;
};

// Contiguous runs of the track's per-frame phonemes (silence "" included), in track time.
std::vector<PhonemeInterval> phoneme_runs(const Track& track);

class PlaySession {
 public:
  explicit PlaySession(const DenseModel& model);  // `model` must outlive the session

  // The track to play (its modes must be the model's: dh::Error naming `what` otherwise); restarts the
  // transport at 0, paused, and leaves the manual pose.
  void set_track(Track track, const std::string& what);
  const Track* track() const { return track_ ? &*track_ : nullptr; }
  PlaybackClock* clock() { return clock_ ? &*clock_ : nullptr; }
  const PlaybackClock* clock() const { return clock_ ? &*clock_ : nullptr; }
  const std::vector<PhonemeInterval>& phoneme_strip() const { return strip_; }
  // The phoneme sounding at the clock's time ("" for silence or without phonemes).
  std::string current_phoneme() const;

  // A second track (a learner's) compared with the first at the same time; same modes required.
  void set_compare_track(Track track, const std::string& what);
  const Track* compare_track() const { return compare_ ? &*compare_ : nullptr; }
  // α of the compared track at the clock's time; empty without one.
  std::vector<float> compare_alpha() const;
  // Per-phoneme differences of the two tracks (sorted, largest first); empty until both are set.
  const TrackComparison& comparison() const { return comparison_; }
  // What the comparison should be read with (tracks of different lengths), or empty.
  const std::string& comparison_note() const { return comparison_note_; }
  // Largest per-vertex distance between the two poses now (mm; 0 without a compared track).
  double current_difference_mm() const;

  // The α (q) on screen now.
  std::vector<float> alpha() const;
  bool manual() const { return manual_; }
  // Manual pose: mode k at `sigmas` standard deviations (clamped to the slider's ±range_sigmas); pauses the
  // track.
  void set_mode(int k, double sigmas);
  double mode_sigmas(int k) const;  // of the pose on screen
  void set_viseme(const std::string& label);  // the model's viseme α; dh::Error listing the labels
  void reset_pose();                          // the mean (α = 0)
  // Back to the track (play, seek): the manual pose is dropped.
  void follow_track() { manual_ = false; }

  int mode_index(const std::string& name) const;  // dh::Error listing the names
  const std::vector<ModeInfo>& modes() const { return modes_; }
  const std::vector<std::pair<std::string, Eigen::VectorXd>>& visemes() const { return visemes_; }

  ViewState view;
  // The camera for the current preset and orbit, for an image of this aspect (width / height).
  Camera camera(float aspect) const;

 private:
  void update_comparison();

  const DenseModel& model_;  // outlives the session
  std::vector<ModeInfo> modes_;
  std::vector<std::pair<std::string, Eigen::VectorXd>> visemes_;
  CameraSubjects subjects_;  // what the camera presets frame
  std::optional<Track> track_, compare_;
  std::optional<PlaybackClock> clock_;
  std::vector<PhonemeInterval> strip_;
  TrackComparison comparison_;
  std::string comparison_note_;
  std::vector<float> manual_alpha_;
  bool manual_ = true;  // no track: the sliders' pose
};

}  // namespace dh
