#include "playback_clock.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "common/error.h"

namespace dh {

namespace {
std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f s", s);
  return text;
}
}  // namespace

PlaybackClock::PlaybackClock(double duration_seconds) : duration_(duration_seconds) {
  if (!(duration_seconds > 0) || !std::isfinite(duration_seconds))
    throw Error("playback: the track's duration must be positive and finite, got " +
                std::to_string(duration_seconds));
}

void PlaybackClock::play() {
  if (time_ >= duration_ && !loop_ && !repeat_) time_ = 0;  // replay a finished track from its start
  playing_ = true;
}

void PlaybackClock::pause() {
  playing_ = false;
}

void PlaybackClock::seek(double t_seconds) {
  if (std::isnan(t_seconds)) throw Error("playback: cannot seek to NaN");
  time_ = std::clamp(t_seconds, 0.0, duration_);
}

void PlaybackClock::step(int frames, double fps) {
  if (!(fps > 0) || !std::isfinite(fps))
    throw Error("playback: a frame step needs a positive frame rate, got " + std::to_string(fps));
  playing_ = false;
  time_ = std::clamp(time_ + frames / fps, 0.0, duration_);
}

double PlaybackClock::set_speed(double speed) {
  if (std::isnan(speed)) throw Error("playback: the speed is NaN");
  speed_ = std::clamp(speed, min_speed, max_speed);
  return speed_;
}

void PlaybackClock::loop(double a_seconds, double b_seconds) {
  const std::string values = "A = " + seconds_text(a_seconds) + ", B = " + seconds_text(b_seconds);
  if (!(a_seconds < b_seconds))  // also rejects NaN
    throw Error("playback: the A–B loop needs A before B, got " + values);
  if (!(a_seconds >= 0) || !(b_seconds <= duration_))
    throw Error("playback: the A–B loop must lie within the track (0 to " + seconds_text(duration_) +
                "), got " + values);
  loop_ = LoopRange{a_seconds, b_seconds};
}

ClockStep PlaybackClock::advance(double elapsed_seconds) {
  if (!playing_) return ClockStep::continued;
  time_ += std::max(elapsed_seconds, 0.0) * speed_;  // NaN elapsed: max keeps 0
  return settle();
}

ClockStep PlaybackClock::sync_to_audio(double audio_seconds_played) {
  if (!playing_ || std::isnan(audio_seconds_played)) return ClockStep::continued;
  time_ = std::max(audio_seconds_played, 0.0);
  return settle();
}

ClockStep PlaybackClock::settle() {
  if (loop_ && time_ >= loop_->b) {
    // Carry the overshoot into the loop (an elapsed longer than b − a wraps more than once), so a stalled
    // frame does not shift the phase of a repeated syllable.
    const double length = loop_->b - loop_->a;
    time_ = loop_->a + std::fmod(time_ - loop_->a, length);
    if (time_ >= loop_->b) time_ = loop_->a;  // rounding of a + fmod(…) up to b
    return ClockStep::wrapped;
  }
  if (time_ < duration_) return ClockStep::continued;
  if (repeat_) {
    time_ = std::fmod(time_, duration_);
    return ClockStep::wrapped;
  }
  time_ = duration_;
  playing_ = false;
  return ClockStep::reached_end;
}

}  // namespace dh
