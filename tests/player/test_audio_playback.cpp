// ctest: one-process
// WAV playback through SDL2 (player/audio_playback.h) on SDL's `disk` audio driver, which writes what a sound
// card would play to a file (SDL_DISKAUDIOFILE), pacing itself by sleeping SDL_DISKAUDIODELAY ms per device
// buffer (default: the buffer's length, truncated to whole ms; SDL2's only pace setting: the hint
// SDL_AUDIO_DISK_TIMESCALE is SDL3's). One process for the file: the lip-sync case
// takes ~30 s of mostly sleeping, and as one CTest entry with a high COST it starts first and overlaps the
// other tests.
//
// The disk driver also writes silence while the device is paused (before play_from, during pause) and after
// the queue runs dry, so the tests play content that has no all-zero frame and find it in the file by that.
#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "audio_playback.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/test_output.h"
#include "formats/wav_io.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

fs::path output_dir() {
  return dh::test::output_dir("audio_playback");
}

// Points SDL's audio at the disk driver writing `name` (before SDL's audio starts: AudioPlayback does that).
fs::path use_disk_driver(const std::string& name, int delay_ms = -1) {
  const fs::path file = output_dir() / name;
  fs::remove(file);
  setenv("SDL_AUDIODRIVER", "disk", 1);
  setenv("SDL_DISKAUDIOFILE", file.c_str(), 1);
  if (delay_ms >= 0)
    setenv("SDL_DISKAUDIODELAY", std::to_string(delay_ms).c_str(), 1);
  else
    unsetenv("SDL_DISKAUDIODELAY");
  return file;
}

// 16-bit samples that are never 0 (so no frame of content looks like the driver's silence), in a pattern
// whose order a comparison would notice.
std::vector<std::int16_t> nonzero_pcm16(int count) {
  std::vector<std::int16_t> samples(count);
  for (int i = 0; i < count; ++i) samples[i] = static_cast<std::int16_t>(1 + (i * 7919) % 32000);
  return samples;
}

// Stereo float32: a tone and a ramp, both > 0.
dh::WavAudio nonzero_stereo_float(double seconds, int rate) {
  std::vector<float> values(2 * static_cast<std::size_t>(seconds * rate));
  for (std::size_t i = 0; i < values.size() / 2; ++i) {
    values[2 * i] =
        0.5f +
        0.25f * static_cast<float>(std::sin(2 * std::numbers::pi * 220.0 * static_cast<double>(i) / rate));
    values[2 * i + 1] = 0.01f + 0.9f * static_cast<float>(i % 4800) / 4800.0f;
  }
  return {dh::WavSampleFormat::float32, 2, rate, dh::float32_bytes(values)};
}

void pump_until_finished(dh::AudioPlayback& audio, double timeout_seconds) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_seconds);
  while (!audio.finished() && Clock::now() < deadline) {
    audio.pump();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  REQUIRE_MESSAGE(audio.finished(), "playback did not finish within " << timeout_seconds << " s");
}

std::vector<std::byte> file_bytes(const fs::path& path) {
  const std::string text = dh::read_file_bytes(path);
  const auto* begin = reinterpret_cast<const std::byte*>(text.data());
  return {begin, begin + text.size()};
}

std::uintmax_t file_size_or_0(const fs::path& path) {
  std::error_code error;
  const std::uintmax_t size = fs::file_size(path, error);
  return error ? 0 : size;
}

bool frame_is_zero(const std::vector<std::byte>& bytes, std::size_t at, int frame_bytes) {
  for (int k = 0; k < frame_bytes; ++k)
    if (bytes[at + k] != std::byte{0}) return false;
  return true;
}

// The frames of `bytes` that are not all zero, in order: what the device played, without its silence.
std::vector<std::byte> without_silent_frames(const std::vector<std::byte>& bytes, int frame_bytes) {
  std::vector<std::byte> kept;
  for (std::size_t at = 0; at + frame_bytes <= bytes.size(); at += frame_bytes)
    if (!frame_is_zero(bytes, at, frame_bytes))
      kept.insert(kept.end(), bytes.begin() + at, bytes.begin() + at + frame_bytes);
  return kept;
}

}  // namespace

TEST_CASE("audio playback: the disk driver receives the WAV's samples bit for bit, in order") {
  const fs::path wav = output_dir() / "one_second.wav";
  dh::write_wav(wav, nonzero_pcm16(22050), 22050);  // espeak-ng's format: 16-bit mono 22 050 Hz
  const fs::path out = use_disk_driver("one_second.raw");
  std::int64_t buffer_bytes = 0;
  dh::WavAudio played;
  {
    dh::AudioPlayback audio(dh::read_wav(wav));
    CHECK(audio.driver_name() == "disk");
    buffer_bytes = static_cast<std::int64_t>(std::lround(audio.device_buffer_seconds() * 44100));
    CHECK(buffer_bytes == 512);  // 10 ms asked → 256 frames (11.6 ms) of 2 bytes
    std::this_thread::sleep_for(std::chrono::milliseconds(30));  // the driver writes silence while paused
    audio.play_from(0);
    pump_until_finished(audio, 5.0);
    CHECK(audio.clock_seconds() == doctest::Approx(1.0).epsilon(1e-12));
    played = audio.audio();
  }  // closing the device flushes the file
  const std::vector<std::byte> raw = file_bytes(out);
  std::size_t first = 0;
  while (first < raw.size() && raw[first] == std::byte{0}) ++first;
  first -= first % 2;
  INFO("leading silence: " << first << " bytes, file " << raw.size() << " bytes");
  CHECK(first % buffer_bytes == 0);  // silence comes in whole device buffers
  REQUIRE(raw.size() >= first + played.data.size());
  CHECK(std::equal(played.data.begin(), played.data.end(), raw.begin() + static_cast<std::ptrdiff_t>(first)));
  const auto after = raw.begin() + static_cast<std::ptrdiff_t>(first + played.data.size());
  CHECK(std::all_of(after, raw.end(), [](std::byte b) { return b == std::byte{0}; }));
}

TEST_CASE("audio playback: play from 0.5 s, pause and resume: the rest of the file, once, clock held") {
  const dh::WavAudio source = nonzero_stereo_float(1.5, 48000);
  const fs::path out = use_disk_driver("seek_pause.raw");
  {
    dh::AudioPlayback audio(source);
    audio.play_from(0.5);
    CHECK(audio.clock_seconds() == 0.5);
    const auto until = Clock::now() + std::chrono::milliseconds(300);
    while (Clock::now() < until) {
      audio.pump();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    audio.pause();
    std::this_thread::sleep_for(std::chrono::milliseconds(30));  // the last buffer taken leaves the device
    const double held = audio.clock_seconds();
    CHECK(held > 0.6);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    audio.pump();
    CHECK(audio.clock_seconds() == held);
    CHECK(audio.paused());
    audio.resume();
    pump_until_finished(audio, 5.0);
    CHECK(audio.clock_seconds() == doctest::Approx(1.5).epsilon(1e-12));
  }
  const std::vector<std::byte> expected(source.data.begin() + 24000 * 8, source.data.end());
  const std::vector<std::byte> heard = without_silent_frames(file_bytes(out), 8);
  CHECK(heard.size() == expected.size());
  CHECK(heard == expected);
}

TEST_CASE("audio playback: no device gives a clear error naming the driver") {
  setenv("SDL_AUDIODRIVER", "no-such-driver", 1);
  std::string message;
  try {
    dh::AudioPlayback audio(nonzero_stereo_float(0.1, 48000));
  } catch (const dh::Error& e) {
    message = e.what();
  }
  unsetenv("SDL_AUDIODRIVER");
  CHECK(message.find("audio: SDL cannot start its audio with driver 'no-such-driver' (SDL_AUDIODRIVER): ") ==
        0);
}

// Issue: "lip sync stays within one frame over a 60 s track (test it with SDL's disk audio driver)".
// Sampled every ~8 ms while pumping (about 17 ms of audio: the driver runs ~2× real time here), the clock is
// compared with what the driver has written by then: the content frames (non-zero) in the file's first
// `size` bytes. 48 kHz stereo float32 because the driver writes through a stdio FILE that holds up to
// 4096 bytes before they reach the file: at 384 kB/s that is 10.7 ms, below a frame (at 22 050 Hz mono
// 16-bit it would be 93 ms, and the file size could not check one frame at all). The clock itself does not
// depend on the format: its step is one device buffer (here 512 frames, 10.7 ms).
TEST_CASE("audio playback: lip sync, the clock stays within one frame of the disk output over 60 s") {
  constexpr double frame = 1.0 / 60, duration = 60.0;
  constexpr int rate = 48000, frame_bytes = 8;
  const fs::path out = use_disk_driver("lip_sync.raw", 5);  // 5 ms per 10.7 ms buffer: ~2× real time
  // The file's size is read just before and just after the clock: when the driver wrote in between, what
  // had been written at the clock's instant lies between the two.
  struct Sample {
    double wall, clock;
    std::uintmax_t size_before, size_after;
  };
  std::vector<Sample> samples;
  double final_clock = 0;
  const auto start = Clock::now();
  {
    dh::AudioPlayback audio(nonzero_stereo_float(duration, rate));
    audio.play_from(0);
    auto next = Clock::now();
    while (!audio.finished() && Clock::now() - start < std::chrono::seconds(150)) {
      audio.pump();
      const std::uintmax_t before = file_size_or_0(out);
      const double clock = audio.clock_seconds();
      samples.push_back(
          {std::chrono::duration<double>(Clock::now() - start).count(), clock, before, file_size_or_0(out)});
      next += std::chrono::milliseconds(8);
      std::this_thread::sleep_until(next);
    }
    REQUIRE(audio.finished());
    final_clock = audio.clock_seconds();
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  const std::vector<std::byte> raw = file_bytes(out);
  // content_before[i]: content frames among the file's first i frames.
  std::vector<std::int64_t> content_before(raw.size() / frame_bytes + 1, 0);
  for (std::size_t i = 0; i + 1 < content_before.size(); ++i)
    content_before[i + 1] = content_before[i] + (frame_is_zero(raw, i * frame_bytes, frame_bytes) ? 0 : 1);
  REQUIRE(content_before.back() == static_cast<std::int64_t>(duration * rate));
  const auto content_seconds = [&](std::uintmax_t size) {
    const std::size_t frames = std::min<std::size_t>(size / frame_bytes, content_before.size() - 1);
    return static_cast<double>(content_before[frames]) / rate;
  };

  double worst = 0, previous = 0, first_mean = 0, last_mean = 0;
  int first_count = 0, last_count = 0;
  bool monotonic = true;
  for (const Sample& s : samples) {
    const double written_before = content_seconds(s.size_before),
                 written_after = content_seconds(s.size_after);
    const double error = s.clock < written_before  ? s.clock - written_before
                         : s.clock > written_after ? s.clock - written_after
                                                   : 0.0;
    worst = std::max(worst, std::abs(error));
    monotonic = monotonic && s.clock >= previous;
    previous = s.clock;
    if (s.clock > 0.5 && s.clock < 5.5) first_mean += error, ++first_count;
    if (s.clock > duration - 5.5 && s.clock < duration - 0.5) last_mean += error, ++last_count;
  }
  first_mean /= std::max(first_count, 1);
  last_mean /= std::max(last_count, 1);
  std::printf(
      "lip sync over %.0f s of audio (%.1f s wall, %zu samples): worst |clock - written| %.2f ms, mean "
      "%.2f ms in the first 5 s and %.2f ms in the last 5 s (drift %.2f ms); the device ran at %.2f× wall "
      "time\n",
      duration, wall, samples.size(), 1e3 * worst, 1e3 * first_mean, 1e3 * last_mean,
      1e3 * (last_mean - first_mean), samples.back().clock / samples.back().wall);
  CHECK(monotonic);
  CHECK(worst <= frame);
  CHECK(std::abs(last_mean - first_mean) <= frame / 4);
  CHECK(final_clock == duration);
}
