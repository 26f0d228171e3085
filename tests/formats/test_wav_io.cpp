// WAV read/write (offline/formats/wav_io.h): round trips of every supported format, files as other tools
// write them (extensible fmt, extra chunks), and truncated or garbage files with the message a user sees.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/test_output.h"
#include "formats/wav_io.h"

namespace fs = std::filesystem;

namespace {

fs::path output_dir() {
  return dh::test::output_dir("wav_io");
}

std::string read_error(const fs::path& path) {
  try {
    dh::read_wav(path);
  } catch (const dh::Error& e) {
    return e.what();
  }
  return "";
}

fs::path write_bytes(const std::string& name, const std::string& bytes) {
  const fs::path path = output_dir() / name;
  dh::write_file_atomic(path, bytes);
  return path;
}

std::vector<std::int16_t> ramp(int n) {
  std::vector<std::int16_t> samples(n);
  for (int i = 0; i < n; ++i) samples[i] = static_cast<std::int16_t>((i * 7919) % 65536 - 32768);
  return samples;
}

}  // namespace

TEST_CASE("wav: 16-bit mono written by write_wav reads back bit for bit") {
  const std::vector<std::int16_t> samples = ramp(22050 + 3);
  const fs::path path = output_dir() / "mono16.wav";
  dh::write_wav(path, samples, 22050);
  CHECK(fs::file_size(path) == 44 + 2 * samples.size());  // the plain 44-byte header players expect
  const dh::WavAudio audio = dh::read_wav(path);
  CHECK(audio.format == dh::WavSampleFormat::pcm16);
  CHECK(audio.channels == 1);
  CHECK(audio.sample_rate == 22050);
  CHECK(audio.frame_count() == static_cast<std::int64_t>(samples.size()));
  CHECK(audio.duration() == doctest::Approx((22050 + 3) / 22050.0));
  CHECK(audio.data == dh::pcm16_bytes(samples));
  std::int16_t first, last;
  std::memcpy(&first, audio.data.data(), 2);
  std::memcpy(&last, audio.data.data() + audio.data.size() - 2, 2);
  CHECK(first == samples.front());
  CHECK(last == samples.back());
}

TEST_CASE("wav: stereo 16-bit and stereo float 32-bit round trip") {
  dh::WavAudio stereo;
  stereo.channels = 2;
  stereo.sample_rate = 48000;
  stereo.data = dh::pcm16_bytes(ramp(2 * 4800));
  dh::write_wav(output_dir() / "stereo16.wav", stereo);
  const dh::WavAudio back16 = dh::read_wav(output_dir() / "stereo16.wav");
  CHECK(back16.channels == 2);
  CHECK(back16.sample_rate == 48000);
  CHECK(back16.frame_count() == 4800);
  CHECK(back16.data == stereo.data);

  std::vector<float> values(2 * 1000);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<float>(std::sin(0.01 * i)) * 0.9f;
  dh::WavAudio f32{dh::WavSampleFormat::float32, 2, 44100, dh::float32_bytes(values)};
  dh::write_wav(output_dir() / "stereo32f.wav", f32);
  const dh::WavAudio back32 = dh::read_wav(output_dir() / "stereo32f.wav");
  CHECK(back32.format == dh::WavSampleFormat::float32);
  CHECK(back32.bytes_per_frame() == 8);
  CHECK(back32.data == f32.data);
  float second;
  std::memcpy(&second, back32.data.data() + 4, 4);
  CHECK(second == values[1]);
}

TEST_CASE("wav: WAVE_FORMAT_EXTENSIBLE and extra chunks (LIST, odd-sized) are read") {
  // A 16-bit mono file as some recorders write it: a LIST chunk of odd size (padded) before an extensible
  // fmt.
  std::string bytes = dh::encode_wav({dh::WavSampleFormat::pcm16, 1, 16000, dh::pcm16_bytes(ramp(100))});
  std::string fmt(40, '\0');
  const std::string plain_fmt = bytes.substr(20, 16);
  fmt.replace(0, 16, plain_fmt);
  fmt[0] = static_cast<char>(0xFE), fmt[1] = static_cast<char>(0xFF);  // tag 0xFFFE
  fmt[16] = 22;                                                        // cbSize
  fmt[24] = 1;                                                         // sub-format PCM
  const std::string list = std::string("LIST") + std::string("\x03\0\0\0", 4) + "abc" + '\0';
  const std::string data_chunk = bytes.substr(36);
  std::string body = "WAVE" + list + "fmt " + std::string("\x28\0\0\0", 4) + fmt + data_chunk;
  const auto riff_size = static_cast<std::uint32_t>(body.size());
  std::string file = "RIFF";
  for (int i = 0; i < 4; ++i) file += static_cast<char>((riff_size >> (8 * i)) & 0xFF);
  file += body;
  const dh::WavAudio audio = dh::read_wav(write_bytes("extensible.wav", file));
  CHECK(audio.sample_rate == 16000);
  CHECK(audio.data == dh::pcm16_bytes(ramp(100)));
}

TEST_CASE("wav: truncated and garbage files give an error naming the file, the byte and what was expected") {
  const std::string good =
      dh::encode_wav({dh::WavSampleFormat::pcm16, 1, 22050, dh::pcm16_bytes(ramp(1000))});

  const fs::path truncated = write_bytes("truncated.wav", good.substr(0, 44 + 500));
  const std::string cut = read_error(truncated);
  CHECK(cut.find(truncated.string() + ": at byte 36 (chunk 'data'): ") == 0);
  CHECK(cut.find("the chunk says 2000 bytes but the file ends 500 bytes after its header") !=
        std::string::npos);

  const fs::path header_only = write_bytes("header_only.wav", good.substr(0, 40));
  CHECK(read_error(header_only).find("without a 'data' chunk") != std::string::npos);

  const fs::path tiny = write_bytes("tiny.wav", "RIFF");
  CHECK(read_error(tiny) == tiny.string() +
                                ": at byte 0: expected a RIFF WAVE header ('RIFF', size, 'WAVE'), "
                                "found only 4 bytes");

  const fs::path text = write_bytes("text.wav", "this is not a WAV file at all, just text\n");
  const std::string garbage = read_error(text);
  CHECK(garbage.find(text.string() + ": at byte 0: expected a RIFF WAVE header") == 0);
  CHECK(garbage.find("found 'this' … 'not '") != std::string::npos);

  std::string bits24 = good;
  bits24[34] = 24;  // bits per sample
  const std::string depth = read_error(write_bytes("bits24.wav", bits24));
  CHECK(depth.find(
            "at byte 12 (chunk 'fmt '): expected PCM 16-bit or IEEE float 32-bit samples, found format 1 "
            "with 24 bits") != std::string::npos);

  std::string six_channels = good;
  six_channels[22] = 6;
  CHECK(read_error(write_bytes("six.wav", six_channels)).find("expected 1 or 2 channels, found 6") !=
        std::string::npos);

  std::string odd_data = good;
  odd_data[40] = static_cast<char>(0xCF);  // data size 1999: not whole 2-byte frames
  odd_data[41] = 0x07;
  CHECK(read_error(write_bytes("odd.wav", odd_data))
            .find("expected whole frames of 2 bytes, found 1999 bytes") != std::string::npos);

  CHECK(read_error(output_dir() / "missing.wav").find("missing.wav") != std::string::npos);
}
