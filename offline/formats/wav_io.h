// WAV (RIFF WAVE) audio: the reader the player plays from and the writer `say` writes with.
//
// Read: PCM 16-bit and IEEE float 32-bit, mono or stereo, any sample rate; WAVE_FORMAT_EXTENSIBLE with one of
// those two sub-formats; chunks other than `fmt ` and `data` (LIST, fact, cue …) are skipped. The samples are
// kept as the file's little-endian bytes, which is what SDL's AUDIO_S16LSB / AUDIO_F32LSB take, so playback
// queues them without conversion.
// Write: the same formats (fmt chunk of 16 bytes; float files get cbSize and a `fact` chunk, as the spec
// asks).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace dh {

enum class WavSampleFormat { pcm16, float32 };

struct WavAudio {
  WavSampleFormat format = WavSampleFormat::pcm16;
  int channels = 1;             // 1 or 2, interleaved in `data`
  int sample_rate = 22050;      // frames per second (Hz)
  std::vector<std::byte> data;  // the samples as in the file: little endian, frame-interleaved

  int bytes_per_sample() const { return format == WavSampleFormat::pcm16 ? 2 : 4; }
  int bytes_per_frame() const { return bytes_per_sample() * channels; }
  double bytes_per_second() const { return static_cast<double>(bytes_per_frame()) * sample_rate; }
  std::int64_t frame_count() const { return static_cast<std::int64_t>(data.size()) / bytes_per_frame(); }
  double duration() const { return static_cast<double>(frame_count()) / sample_rate; }  // seconds
};

// Throws dh::Error "PATH: at byte N (chunk 'id'): what was expected" for a file that is not one of the
// formats above, is truncated (a chunk running past the end of the file, no `data` chunk) or cannot be read.
WavAudio read_wav(const std::filesystem::path& path);
// The same from bytes in memory; `name` stands for the file in messages.
WavAudio parse_wav(std::span<const std::byte> bytes, const std::string& name);

// The file's bytes (RIFF header, fmt, [fact,] data). `audio.data` holds whole frames.
std::string encode_wav(const WavAudio& audio);
// Atomic (common/atomic_file.h).
void write_wav(const std::filesystem::path& path, const WavAudio& audio);
// 16-bit PCM mono, the format of espeak-ng's speech.
void write_wav(const std::filesystem::path& path, const std::vector<std::int16_t>& samples, int sample_rate);

// Little-endian PCM 16-bit bytes of `samples` (interleaved when there are several channels).
std::vector<std::byte> pcm16_bytes(std::span<const std::int16_t> samples);
std::vector<std::byte> float32_bytes(std::span<const float> samples);

}  // namespace dh
