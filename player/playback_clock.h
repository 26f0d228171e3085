// The player's transport: which instant of the track (seconds from its start) is on screen, under play/pause,
// seek, speed, frame steps and loops. Pure logic: no SDL, no UI, no clock of its own; the frame loop drives
// it.
//
//   PlaybackClock clock(track_duration);
//   clock.play();
//   each frame:
//     if (audio) audio->pump();
//     if (audio && clock.audio_drives_time() != audio_on) {          // play, pause or a speed change
//       audio_on = clock.audio_drives_time();
//       audio_on ? audio->play_from(clock.time()) : audio->pause();
//     }
//     ClockStep step = audio_on ? clock.sync_to_audio(audio->clock_seconds()) : clock.advance(wall_seconds);
//     if (audio_on && step == ClockStep::wrapped) audio->play_from(clock.time());   // loop: re-seek
//   (and after a seek or a step while the audio is on: audio->play_from(clock.time())).
//
// Audio at speeds other than 1×: **muted**. The audio pauses and the clock runs on wall time × speed; back at
// 1× the player restarts the audio at clock.time(). SDL2 has no time-stretch (pitch-preserving speed change):
// its SDL_AudioStream only resamples, which would change the pitch along with the speed, so a slowed voice
// would sound wrong to a learner. At 1× the audio clock is authoritative (lip sync follows what is heard).
#pragma once

#include <optional>

namespace dh {

// What a move of the clock did, so the player knows when the audio must be re-seeked or stopped.
enum class ClockStep {
  continued,    // time moved on (or held) without a jump
  wrapped,      // time passed the loop's end (A–B or the whole track) and jumped back into the loop
  reached_end,  // time reached the end of the track: held there, playback paused
};

struct LoopRange {
  double a = 0;  // s, loop start (inclusive)
  double b = 0;  // s, loop end (exclusive): reaching it jumps back to a
};

class PlaybackClock {
 public:
  static constexpr double min_speed = 0.1;
  static constexpr double max_speed = 2.0;

  // duration: the track's length in seconds, > 0 and finite (dh::Error otherwise). Starts paused at 0, 1×.
  explicit PlaybackClock(double duration_seconds);

  void play();  // at the end of a track that does not loop, play starts again from 0
  void pause();
  bool playing() const { return playing_; }

  // t clamped into [0, duration]. With an A–B loop set, a seek outside [a, b) is allowed; playing on from
  // beyond b wraps into the loop.
  void seek(double t_seconds);
  // Moves `frames` frames (negative: back) of 1/fps s each from the current time, clamped into [0, duration],
  // and pauses: stepping is for looking at single frames. fps > 0 (dh::Error otherwise).
  void step(int frames, double fps);

  // Clamped into [min_speed, max_speed]; returns the speed now in use (a UI shows it). NaN: dh::Error.
  double set_speed(double speed);
  double speed() const { return speed_; }

  // Sets the A–B loop; dh::Error naming both values unless 0 ≤ a < b ≤ duration.
  void loop(double a_seconds, double b_seconds);
  void clear_loop() { loop_.reset(); }
  const std::optional<LoopRange>& loop_range() const { return loop_; }
  // Without an A–B loop: at the end, start again from 0 (true) or stop there (false, the default).
  void set_repeat(bool repeat) { repeat_ = repeat; }
  bool repeat() const { return repeat_; }

  // Frame loop without audio, or with audio muted (speed ≠ 1): time += elapsed × speed while playing.
  // elapsed_seconds ≥ 0 (negative values are taken as 0: a wall clock does not run back).
  ClockStep advance(double elapsed_seconds);
  // Frame loop with audio at 1×: the time becomes the audio's playback clock (track seconds), then the loop
  // and end rules apply. Ignored while paused.
  ClockStep sync_to_audio(double audio_seconds_played);
  // True when the audio should be playing and drive the time: playing at exactly 1×.
  bool audio_drives_time() const { return playing_ && speed_ == 1.0; }

  double time() const { return time_; }  // s from the track's start, in [0, duration]
  double duration() const { return duration_; }

 private:
  ClockStep settle();  // applies the loop and the end of the track to time_

  double duration_;
  double time_ = 0;
  double speed_ = 1.0;
  bool playing_ = false;
  bool repeat_ = false;
  std::optional<LoopRange> loop_;
};

}  // namespace dh
