#include "audio_playback.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/error.h"

namespace dh {

namespace {

std::string sdl_driver_requested() {
  const char* driver = SDL_getenv("SDL_AUDIODRIVER");
  return driver && *driver ? std::string("'") + driver + "' (SDL_AUDIODRIVER)" : "SDL's default";
}

// The power of two of frames nearest (in ratio) to `seconds` at `rate`: SDL asks for a power of two.
Uint16 device_buffer_frames(double seconds, int rate) {
  const double frames = std::max(seconds * rate, 16.0);
  const int exponent = std::clamp(static_cast<int>(std::lround(std::log2(frames))), 4, 15);
  return static_cast<Uint16>(1u << exponent);
}

}  // namespace

AudioPlayback::AudioPlayback(WavAudio audio, const AudioPlaybackOptions& options)
    : audio_(std::move(audio)), options_(options) {
  // SDL would otherwise turn SIGINT/SIGTERM into SDL_QUIT events and the player's own handler
  // (player/interrupt.h: remove temporaries, exit 128 + signal) would not run.
  SDL_SetHint(SDL_HINT_NO_SIGNAL_HANDLERS, "1");
  if (SDL_InitSubSystem(SDL_INIT_AUDIO) != 0)
    throw Error("audio: SDL cannot start its audio with driver " + sdl_driver_requested() + ": " +
                SDL_GetError());
  SDL_AudioSpec wanted{};
  wanted.freq = audio_.sample_rate;
  wanted.format = audio_.format == WavSampleFormat::pcm16 ? AUDIO_S16LSB : AUDIO_F32LSB;
  wanted.channels = static_cast<Uint8>(audio_.channels);
  wanted.samples = device_buffer_frames(options_.device_buffer_seconds, audio_.sample_rate);
  wanted.callback = nullptr;  // the queue API: SDL_QueueAudio
  SDL_AudioSpec obtained{};
  // No allowed changes: SDL converts to whatever the hardware wants, so the WAV's bytes are queued as they
  // are.
  device_ = SDL_OpenAudioDevice(nullptr, 0, &wanted, &obtained, 0);
  if (device_ == 0) {
    const std::string reason = SDL_GetError();
    const char* driver = SDL_GetCurrentAudioDriver();
    SDL_QuitSubSystem(SDL_INIT_AUDIO);
    throw Error("audio: no output device could be opened (SDL driver '" +
                std::string(driver ? driver : "none") + "'): " + reason);
  }
  device_buffer_bytes_ = obtained.size;
}

AudioPlayback::~AudioPlayback() {
  SDL_CloseAudioDevice(device_);
  SDL_QuitSubSystem(SDL_INIT_AUDIO);
}

void AudioPlayback::play_from(double t_seconds) {
  SDL_PauseAudioDevice(device_, 1);  // while paused SDL's audio thread does not touch the queue
  SDL_ClearQueuedAudio(device_);
  const double t = std::clamp(std::isnan(t_seconds) ? 0.0 : t_seconds, 0.0, duration());
  const auto frame = std::min(static_cast<std::int64_t>(t * audio_.sample_rate), audio_.frame_count());
  start_bytes_ = next_bytes_ = frame * audio_.bytes_per_frame();
  queued_bytes_ = padding_bytes_ = 0;
  paused_ = false;
  pump();
  SDL_PauseAudioDevice(device_, 0);
}

void AudioPlayback::pause() {
  SDL_PauseAudioDevice(device_, 1);
  paused_ = true;
}

void AudioPlayback::resume() {
  if (!paused_) return;
  paused_ = false;
  pump();
  SDL_PauseAudioDevice(device_, 0);
}

void AudioPlayback::pump() {
  const std::int64_t frame_bytes = audio_.bytes_per_frame();
  const std::int64_t queued_now = SDL_GetQueuedAudioSize(device_);
  const auto target = static_cast<std::int64_t>(options_.queue_ahead_seconds * audio_.bytes_per_second());
  const auto size = static_cast<std::int64_t>(audio_.data.size());
  const std::int64_t want = std::min(size - next_bytes_, (target - queued_now) / frame_bytes * frame_bytes);
  if (want > 0) {
    if (SDL_QueueAudio(device_, audio_.data.data() + next_bytes_, static_cast<Uint32>(want)) != 0)
      throw Error(std::string("audio: SDL_QueueAudio failed: ") + SDL_GetError());
    next_bytes_ += want;
    queued_bytes_ += want;
  }
  // One buffer of silence after the end: the clock counts a buffer as heard once the device takes the next
  // one, so without it the last buffer of the file would never count and the clock would stop short.
  if (next_bytes_ == size && padding_bytes_ == 0) {
    const std::vector<std::byte> silence(static_cast<std::size_t>(device_buffer_bytes_));  // 0 in s16 and f32
    if (SDL_QueueAudio(device_, silence.data(), static_cast<Uint32>(silence.size())) != 0)
      throw Error(std::string("audio: SDL_QueueAudio failed: ") + SDL_GetError());
    padding_bytes_ = device_buffer_bytes_;
    queued_bytes_ += padding_bytes_;
  }
}

std::int64_t AudioPlayback::bytes_heard() const {
  // Bytes the device has taken from the queue; the last buffer it took is still being played out.
  const std::int64_t taken = queued_bytes_ - static_cast<std::int64_t>(SDL_GetQueuedAudioSize(device_));
  return std::clamp<std::int64_t>(taken - device_buffer_bytes_, 0, next_bytes_ - start_bytes_);
}

double AudioPlayback::clock_seconds() const {
  return static_cast<double>(start_bytes_ + bytes_heard()) / audio_.bytes_per_second();
}

bool AudioPlayback::finished() const {
  return padding_bytes_ > 0 && start_bytes_ + bytes_heard() == static_cast<std::int64_t>(audio_.data.size());
}

double AudioPlayback::device_buffer_seconds() const {
  return static_cast<double>(device_buffer_bytes_) / audio_.bytes_per_second();
}

std::string AudioPlayback::driver_name() const {
  const char* driver = SDL_GetCurrentAudioDriver();
  return driver ? driver : "";
}

}  // namespace dh
