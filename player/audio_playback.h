// WAV playback through SDL2's default audio output, with the clock lip sync follows: the track time that is
// being heard now, from the bytes the device has taken rather than from wall time (which drifts from the
// sound card's crystal over a long track).
//
//   AudioPlayback audio(read_wav("utt.wav"));   // dh::Error when no audio device opens: play without sound
//   audio.play_from(0);
//   each frame: audio.pump(); clock.sync_to_audio(audio.clock_seconds());
//
// Data is queued in small pieces (SDL_QueueAudio) so that a seek or pause takes effect within the queue's
// length (~150 ms) instead of after everything queued. Speed ≠ 1× is not played (see playback_clock.h).
#pragma once

#include <SDL.h>

#include <cstdint>
#include <string>

#include "formats/wav_io.h"

namespace dh {

struct AudioPlaybackOptions {
  // One device buffer, s (rounded to a power of two of frames, as SDL asks). The clock counts a buffer as
  // heard once the device has taken the next one, so this is also the clock's step and its latency
  // allowance; ~10 ms keeps both well under a video frame (16.7 ms at 60 Hz).
  double device_buffer_seconds = 0.010;
  // pump() keeps this much audio queued ahead of the device, s: enough to ride out a slow frame (a frame at
  // 10 frames/s still leaves 50 ms), small enough that a pause or seek answers at once.
  double queue_ahead_seconds = 0.150;
};

class AudioPlayback {
 public:
  // Opens the default output device (SDL_AUDIODRIVER / SDL's own choice) in the WAV's own format, paused.
  // dh::Error naming the driver and SDL's reason when SDL's audio cannot start or no device opens.
  explicit AudioPlayback(WavAudio audio, const AudioPlaybackOptions& options = {});
  ~AudioPlayback();
  AudioPlayback(const AudioPlayback&) = delete;
  AudioPlayback& operator=(const AudioPlayback&) = delete;

  // Drops what is queued and plays from t (s, clamped into [0, duration], rounded down to a sample frame).
  void play_from(double t_seconds);
  void pause();   // the clock holds; the queue is kept
  void resume();  // goes on from where pause() stopped
  bool paused() const { return paused_; }
  // Tops the device's queue up to queue_ahead_seconds. Call every frame (cheap when the queue is full).
  void pump();

  // Track time being heard, s: start + (bytes queued − bytes still queued − one device buffer) / bytes per s,
  // within [start, duration]. Monotonic between play_from() calls.
  double clock_seconds() const;
  // Everything from the start position to the end of the file has been heard.
  bool finished() const;

  double duration() const { return audio_.duration(); }
  double device_buffer_seconds() const;  // the buffer SDL granted
  const WavAudio& audio() const { return audio_; }
  std::string driver_name() const;  // SDL's audio driver in use ("pulseaudio", "alsa", "disk", …)

 private:
  std::int64_t bytes_heard() const;  // content bytes past the start offset that have left the device

  WavAudio audio_;
  AudioPlaybackOptions options_;
  SDL_AudioDeviceID device_ = 0;
  std::int64_t device_buffer_bytes_ = 0;  // SDL's obtained spec.size
  std::int64_t start_bytes_ = 0;          // offset into audio_.data where play_from() started
  std::int64_t next_bytes_ = 0;           // offset of the next byte to queue
  std::int64_t queued_bytes_ = 0;         // queued since play_from(), content and end padding
  std::int64_t padding_bytes_ = 0;        // silence queued after the last content byte (0 or one buffer)
  bool paused_ = true;
};

}  // namespace dh
