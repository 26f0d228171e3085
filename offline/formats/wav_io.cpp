// RIFF WAVE as in Microsoft's "Multimedia Programming Interface and Data Specifications 1.0" (chunks of
// id + little-endian u32 size + body, padded to even sizes) with the WAVE_FORMAT_EXTENSIBLE addition.
#include "formats/wav_io.h"

#include <cstring>

#include "common/atomic_file.h"
#include "common/error.h"

namespace dh {

namespace {

constexpr std::uint16_t format_pcm = 1;
constexpr std::uint16_t format_float = 3;
constexpr std::uint16_t format_extensible = 0xFFFE;

std::uint32_t u32_at(std::span<const std::byte> b, std::size_t at) {
  return std::to_integer<std::uint32_t>(b[at]) | std::to_integer<std::uint32_t>(b[at + 1]) << 8 |
         std::to_integer<std::uint32_t>(b[at + 2]) << 16 | std::to_integer<std::uint32_t>(b[at + 3]) << 24;
}
std::uint16_t u16_at(std::span<const std::byte> b, std::size_t at) {
  return static_cast<std::uint16_t>(std::to_integer<unsigned>(b[at]) | std::to_integer<unsigned>(b[at + 1])
                                                                           << 8);
}
std::string tag_at(std::span<const std::byte> b, std::size_t at) {
  std::string tag(4, ' ');
  std::memcpy(tag.data(), b.data() + at, 4);
  for (char& c : tag)
    if (c < 32 || c > 126) c = '?';  // garbage stays readable in the message
  return tag;
}

struct Chunk {
  std::string id;
  std::size_t header_at = 0;  // byte offset of the chunk's id
  std::span<const std::byte> body;
};

std::string chunk_place(const Chunk& chunk) {
  return "byte " + std::to_string(chunk.header_at) + " (chunk '" + chunk.id + "')";
}

// The fmt chunk into `audio` (format, channels, rate); the extensible form's sub-format decides the format.
void read_fmt(const Chunk& chunk, const std::string& name, WavAudio& audio) {
  const auto b = chunk.body;
  if (b.size() < 16)
    throw file_error(name, chunk_place(chunk),
                     "expected at least 16 bytes of format, found " + std::to_string(b.size()));
  std::uint16_t tag = u16_at(b, 0);
  const int channels = u16_at(b, 2);
  const std::uint32_t rate = u32_at(b, 4), byte_rate = u32_at(b, 8);
  const int block_align = u16_at(b, 12), bits = u16_at(b, 14);
  if (tag == format_extensible) {
    if (b.size() < 40)
      throw file_error(name, chunk_place(chunk),
                       "expected 40 bytes for WAVE_FORMAT_EXTENSIBLE, found " + std::to_string(b.size()));
    tag = u16_at(b, 24);  // the first two bytes of the sub-format GUID are the plain format tag
  }
  if (!(tag == format_pcm && bits == 16) && !(tag == format_float && bits == 32))
    throw file_error(name, chunk_place(chunk),
                     "expected PCM 16-bit or IEEE float 32-bit samples, found format " + std::to_string(tag) +
                         " with " + std::to_string(bits) + " bits");
  if (channels != 1 && channels != 2)
    throw file_error(name, chunk_place(chunk), "expected 1 or 2 channels, found " + std::to_string(channels));
  if (rate == 0 || rate > 1'000'000)
    throw file_error(name, chunk_place(chunk),
                     "expected a sample rate of 1 to 1000000 Hz, found " + std::to_string(rate));
  audio.format = tag == format_pcm ? WavSampleFormat::pcm16 : WavSampleFormat::float32;
  audio.channels = channels;
  audio.sample_rate = static_cast<int>(rate);
  if (block_align != audio.bytes_per_frame() || byte_rate != rate * std::uint32_t(block_align))
    throw file_error(name, chunk_place(chunk),
                     "expected block align " + std::to_string(audio.bytes_per_frame()) + " and byte rate " +
                         std::to_string(rate * std::uint32_t(audio.bytes_per_frame())) + ", found " +
                         std::to_string(block_align) + " and " + std::to_string(byte_rate));
}

// The chunks after the 12-byte RIFF/WAVE header, each checked to lie inside the file.
std::vector<Chunk> split_chunks(std::span<const std::byte> bytes, const std::string& name) {
  if (bytes.size() < 12 || tag_at(bytes, 0) != "RIFF" || tag_at(bytes, 8) != "WAVE")
    throw file_error(name, "byte 0",
                     "expected a RIFF WAVE header ('RIFF', size, 'WAVE'), found " +
                         (bytes.size() < 12 ? "only " + std::to_string(bytes.size()) + " bytes"
                                            : "'" + tag_at(bytes, 0) + "' … '" + tag_at(bytes, 8) + "'"));
  // Bytes past the RIFF chunk's end are not part of the file's audio (some tools append tags there); a size
  // too large (streaming writers leave 0xFFFFFFFF) is read as "up to the end of the file".
  const std::uint64_t riff_end = 8 + std::uint64_t{u32_at(bytes, 4)};
  if (riff_end < bytes.size()) bytes = bytes.first(riff_end);
  std::vector<Chunk> chunks;
  std::size_t at = 12;
  while (at + 8 <= bytes.size()) {
    Chunk chunk{tag_at(bytes, at), at, {}};
    const std::uint64_t size = u32_at(bytes, at + 4);
    const std::uint64_t left = bytes.size() - (at + 8);
    if (size > left)
      throw file_error(name, chunk_place(chunk),
                       "the chunk says " + std::to_string(size) + " bytes but the file ends " +
                           std::to_string(left) + " bytes after its header (truncated?)");
    chunk.body = bytes.subspan(at + 8, size);
    chunks.push_back(chunk);
    at += 8 + size + (size & 1);  // chunks are padded to an even size
  }
  return chunks;
}

void append_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
}
void append_u16(std::string& out, std::uint16_t v) {
  out += static_cast<char>(v & 0xFF);
  out += static_cast<char>(v >> 8);
}

}  // namespace

WavAudio parse_wav(std::span<const std::byte> bytes, const std::string& name) {
  WavAudio audio;
  bool have_fmt = false, have_data = false;
  for (const Chunk& chunk : split_chunks(bytes, name)) {
    if (chunk.id == "fmt ") {
      read_fmt(chunk, name, audio);
      have_fmt = true;
    } else if (chunk.id == "data" && !have_data) {
      if (!have_fmt)
        throw file_error(name, chunk_place(chunk), "expected the 'fmt ' chunk before the 'data' chunk");
      if (chunk.body.size() % static_cast<std::size_t>(audio.bytes_per_frame()) != 0)
        throw file_error(name, chunk_place(chunk),
                         "expected whole frames of " + std::to_string(audio.bytes_per_frame()) +
                             " bytes, found " + std::to_string(chunk.body.size()) + " bytes");
      audio.data.assign(chunk.body.begin(), chunk.body.end());
      have_data = true;
    }
  }
  if (!have_fmt || !have_data)
    throw file_error(name, "byte " + std::to_string(bytes.size()),
                     std::string("the file ends without a '") + (have_fmt ? "data" : "fmt ") + "' chunk");
  return audio;
}

WavAudio read_wav(const std::filesystem::path& path) {
  const std::string bytes = read_file_bytes(path);
  return parse_wav(std::as_bytes(std::span(bytes.data(), bytes.size())), path.string());
}

std::string encode_wav(const WavAudio& audio) {
  const bool is_float = audio.format == WavSampleFormat::float32;
  const auto data_bytes = static_cast<std::uint32_t>(audio.data.size());
  const std::uint32_t fmt_size = is_float ? 18 : 16;  // non-PCM formats carry cbSize (= 0 here)
  const std::uint32_t fact_size = is_float ? 12 : 0;
  std::string out;
  out.reserve(44 + 2 + fact_size + data_bytes);
  out += "RIFF";
  append_u32(out, 4 + (8 + fmt_size) + fact_size + (8 + data_bytes) + (data_bytes & 1));
  out += "WAVEfmt ";
  append_u32(out, fmt_size);
  append_u16(out, is_float ? format_float : format_pcm);
  append_u16(out, static_cast<std::uint16_t>(audio.channels));
  append_u32(out, static_cast<std::uint32_t>(audio.sample_rate));
  append_u32(out, static_cast<std::uint32_t>(audio.bytes_per_second()));
  append_u16(out, static_cast<std::uint16_t>(audio.bytes_per_frame()));
  append_u16(out, static_cast<std::uint16_t>(8 * audio.bytes_per_sample()));
  if (is_float) {
    append_u16(out, 0);
    out += "fact";
    append_u32(out, 4);
    append_u32(out, static_cast<std::uint32_t>(audio.frame_count()));
  }
  out += "data";
  append_u32(out, data_bytes);
  out.append(reinterpret_cast<const char*>(audio.data.data()), audio.data.size());
  if (data_bytes & 1) out += '\0';
  return out;
}

void write_wav(const std::filesystem::path& path, const WavAudio& audio) {
  write_file_atomic(path, encode_wav(audio));
}

void write_wav(const std::filesystem::path& path, const std::vector<std::int16_t>& samples, int sample_rate) {
  WavAudio audio;
  audio.sample_rate = sample_rate;
  audio.data = pcm16_bytes(samples);
  write_wav(path, audio);
}

std::vector<std::byte> pcm16_bytes(std::span<const std::int16_t> samples) {
  std::vector<std::byte> bytes(samples.size() * 2);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto v = static_cast<std::uint16_t>(samples[i]);
    bytes[2 * i] = static_cast<std::byte>(v & 0xFF);
    bytes[2 * i + 1] = static_cast<std::byte>(v >> 8);
  }
  return bytes;
}

std::vector<std::byte> float32_bytes(std::span<const float> samples) {
  std::vector<std::byte> bytes(samples.size() * 4);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    std::uint32_t v;
    std::memcpy(&v, &samples[i], 4);
    for (int k = 0; k < 4; ++k) bytes[4 * i + k] = static_cast<std::byte>((v >> (8 * k)) & 0xFF);
  }
  return bytes;
}

}  // namespace dh
