// C3D marker files, read (Intel, DEC, SGI/MIPS; float and scaled int16) and written (Intel).
// Follows "The C3D File Format User Guide" (c3d.org): header section (block 1), parameter section (block
// given by header byte 1; 4-byte parameter header whose byte 4 is the processor type; then group and
// parameter records), data section from POINT:DATA_START (per frame: x, y, z, residual per point, then the
// analog values).
//
// Index: file loading · parameter parsing (parse_c3d) · layout resolution · read_c3d · write_c3d.
#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <span>
#include <string>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/c3d.h"
#include "formats/marker_io.h"

namespace dh {

namespace {

constexpr std::size_t kBlock = 512;
constexpr int kKey = 0x50;

using Bytes = std::span<const unsigned char>;

std::string at_byte(std::size_t offset) { return "byte " + std::to_string(offset); }

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::toupper(static_cast<unsigned char>(a[i])) != std::toupper(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

std::string trim(std::string s) {
  auto blank = [](char c) { return c == ' ' || c == '\0' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.back())) s.pop_back();
  std::size_t first = 0;
  while (first < s.size() && blank(s[first])) ++first;
  return s.substr(first);
}

// The header and parameter sections lie within the first 510 blocks (parameter block byte <= 255, at most 255
// parameter blocks), so that prefix is all parse_c3d needs; the data section is streamed in chunks. Nothing
// is allocated from a count in the file before the count has been checked against the file's size.
constexpr std::size_t kPrefixBytes = 510 * kBlock;

struct OpenC3d {
  std::ifstream in;
  std::size_t size = 0;
  std::string prefix;
};

OpenC3d open_c3d(const std::filesystem::path& path) {
  OpenC3d f;
  f.in.open(path, std::ios::binary);
  if (!f.in) throw Error(path.string() + ": cannot open for reading");
  f.in.seekg(0, std::ios::end);
  const std::streamoff size = f.in.tellg();
  if (size < 0) throw Error(path.string() + ": cannot read");
  f.size = static_cast<std::size_t>(size);
  f.in.seekg(0, std::ios::beg);
  f.prefix.resize(std::min(f.size, kPrefixBytes));
  if (!f.prefix.empty() && !f.in.read(f.prefix.data(), static_cast<std::streamsize>(f.prefix.size())))
    throw Error(path.string() + ": cannot read");
  return f;
}

// ---- parameter parsing ---------------------------------------------------------------------------------

// The header (block 1) and the 4-byte parameter header: sizes, processor, the header words. Returns the
// byte where the parameter section starts.
std::size_t parse_header(Bytes bytes, std::size_t file_size, const std::string& file, C3dInfo& info) {
  info.file_size = file_size;
  if (file_size < kBlock)
    throw file_error(file, at_byte(file_size),
                     "truncated: a C3D file starts with a 512-byte header, the file has only " +
                         std::to_string(file_size) + " bytes");
  info.parameter_block = bytes[0];
  info.key = bytes[1];
  if (info.key != kKey)
    throw file_error(file, at_byte(1),
                     "not a C3D file: header byte 2 is " + std::to_string(info.key) + ", expected 0x50 ('P')");
  if (info.parameter_block < 2)
    throw file_error(file, at_byte(0),
                     "header byte 1 (parameter block) is " + std::to_string(info.parameter_block) +
                         ", expected a block number >= 2");
  const std::size_t param_start = (static_cast<std::size_t>(info.parameter_block) - 1) * kBlock;
  if (param_start + 4 > file_size)
    throw file_error(file, at_byte(param_start),
                     "truncated: the parameter section (block " + std::to_string(info.parameter_block) +
                         ") lies beyond the end of the file (" + std::to_string(file_size) + " bytes)");
  info.parameter_header_byte1 = bytes[param_start];
  info.parameter_header_byte2 = bytes[param_start + 1];
  info.parameter_blocks = bytes[param_start + 2];
  const int processor = bytes[param_start + 3];
  if (processor < 84 || processor > 86)
    throw file_error(file, at_byte(param_start + 3),
                     "processor type byte is " + std::to_string(processor) +
                         ", expected 84 (Intel), 85 (DEC) or 86 (SGI/MIPS)");
  info.processor = static_cast<C3dProcessor>(processor);
  const C3dProcessor proc = info.processor;

  for (int w = 0; w < 256; ++w) info.header_words[w] = c3d::decode_u16(&bytes[2 * w], proc);
  info.header_points = info.header_words[1];
  info.header_analog_values_per_frame = info.header_words[2];
  info.header_first_frame = info.header_words[3];
  info.header_last_frame = info.header_words[4];
  info.header_max_gap = info.header_words[5];
  info.header_scale = c3d::decode_f32(&bytes[12], proc);
  info.header_data_start = info.header_words[8];
  info.header_analog_samples_per_frame = info.header_words[9];
  info.header_rate = c3d::decode_f32(&bytes[20], proc);
  return param_start;
}

// The parameter section's bytes, bounded by its declared end: every read of a record is checked first.
struct ParameterSection {
  Bytes bytes;
  std::size_t end = 0;
  C3dProcessor processor = C3dProcessor::Intel;
  const std::string& file;

  void need(std::size_t record, std::size_t until, const char* what) const {
    if (until > end)
      throw file_error(file, at_byte(record),
                       std::string("parameter record runs past the end of the parameter section (byte ") +
                           std::to_string(end) + ") while reading its " + what);
  }
  std::string text(std::size_t at, std::size_t length) const {
    return trim(std::string(reinterpret_cast<const char*>(&bytes[at]), length));
  }
};

// The values of a parameter record from its type byte at `body` on, and its description.
void read_parameter_values(const ParameterSection& section, std::size_t record, std::size_t body,
                           C3dParameter& parameter) {
  const Bytes bytes = section.bytes;
  section.need(record, body + 2, "type and dimension count");
  parameter.type = static_cast<std::int8_t>(bytes[body]);
  const int dimension_count = bytes[body + 1];
  if (parameter.type != -1 && parameter.type != 1 && parameter.type != 2 && parameter.type != 4)
    throw file_error(section.file, at_byte(body),
                     "parameter " + parameter.name + " has type " + std::to_string(parameter.type) +
                         ", expected -1 (char), 1 (byte), 2 (int16) or 4 (float)");
  if (dimension_count > 7)
    throw file_error(section.file, at_byte(body + 1),
                     "parameter " + parameter.name + " has " + std::to_string(dimension_count) +
                         " dimensions, expected at most 7");
  body += 2;
  section.need(record, body + dimension_count, "dimensions");
  std::size_t elements = 1;
  for (int d = 0; d < dimension_count; ++d) {
    parameter.dimensions.push_back(bytes[body + d]);
    elements *= bytes[body + d];
  }
  body += dimension_count;
  const std::size_t element_size = static_cast<std::size_t>(std::abs(parameter.type));
  section.need(record, body + elements * element_size, "data");
  const unsigned char* data = &bytes[body];
  if (parameter.type == -1) {
    std::size_t length = dimension_count == 0 ? 1 : static_cast<std::size_t>(parameter.dimensions[0]);
    std::size_t count = dimension_count <= 1 ? 1 : (length == 0 ? 0 : elements / length);
    for (std::size_t s = 0; s < count; ++s)
      parameter.strings.push_back(
          trim(std::string(reinterpret_cast<const char*>(data + s * length), length)));
  } else {
    parameter.numbers.reserve(elements);
    for (std::size_t e = 0; e < elements; ++e) {
      const unsigned char* p = data + e * element_size;
      if (parameter.type == 1)
        parameter.numbers.push_back(p[0]);
      else if (parameter.type == 2)
        parameter.numbers.push_back(c3d::decode_i16(p, section.processor));
      else
        parameter.numbers.push_back(c3d::decode_f32(p, section.processor));
    }
  }
  body += elements * element_size;
  section.need(record, body + 1, "description length");
  const std::size_t dlen = bytes[body];
  section.need(record, body + 1 + dlen, "description");
  parameter.description = section.text(body + 1, dlen);
}

// `bytes` holds the file's first min(file_size, kPrefixBytes) bytes: the header, then the group and
// parameter records one after the other (each says where the next starts).
C3dInfo parse_c3d(Bytes bytes, std::size_t file_size, const std::string& file) {
  C3dInfo info;
  const std::size_t param_start = parse_header(bytes, file_size, file, info);
  if (info.parameter_blocks == 0)
    throw file_error(file, at_byte(param_start + 2), "parameter block count is 0, expected at least 1");
  const std::size_t section_end = param_start + static_cast<std::size_t>(info.parameter_blocks) * kBlock;
  if (section_end > file_size)
    throw file_error(file, at_byte(param_start + 2),
                     "truncated: the parameter section declares " + std::to_string(info.parameter_blocks) +
                         " blocks (to byte " + std::to_string(section_end) + ") but the file has only " +
                         std::to_string(file_size) + " bytes");
  // Within the prefix by construction: section_end <= (254 + 255) blocks and <= file_size.
  const ParameterSection section{bytes, section_end, info.processor, file};

  std::vector<std::pair<int, std::string>> groups;  // id (positive), name
  std::size_t pos = param_start + 4;
  while (true) {
    const std::size_t record = pos;
    section.need(record, pos + 2, "name length and id");
    const auto name_length_raw = static_cast<std::int8_t>(bytes[pos]);
    const auto id = static_cast<std::int8_t>(bytes[pos + 1]);
    if (name_length_raw == 0) break;  // some writers end the section with an empty record
    const std::size_t name_length = static_cast<std::size_t>(std::abs(static_cast<int>(name_length_raw)));
    section.need(record, pos + 2 + name_length + 2, "name and next-record offset");
    const std::string name = section.text(pos + 2, name_length);
    const std::size_t offset_field = pos + 2 + name_length;
    const std::uint16_t next_offset = c3d::decode_u16(&bytes[offset_field], info.processor);
    const std::size_t body = offset_field + 2;
    if (id < 0) {
      section.need(record, body + 1, "description length");
      section.need(record, body + 1 + bytes[body], "description");
      groups.emplace_back(-static_cast<int>(id), name);
    } else if (id > 0) {
      C3dParameter parameter;
      parameter.name = name;
      parameter.group_id = id;
      parameter.locked = name_length_raw < 0;
      parameter.offset = record;
      read_parameter_values(section, record, body, parameter);
      info.parameters.push_back(std::move(parameter));
    } else {
      throw file_error(file, at_byte(record + 1),
                       "parameter record has id 0, expected a group (negative) or parameter (positive) id");
    }
    if (next_offset == 0) break;  // the last record
    pos = offset_field + next_offset;
    if (pos > section_end)  // a zero-length end record may sit exactly at the end
      throw file_error(file, at_byte(offset_field),
                       "next-record offset " + std::to_string(next_offset) +
                           " points past the end of the parameter section (byte " + std::to_string(section_end) +
                           ")");
  }
  // Records may come before their group's record: resolve names afterwards.
  for (C3dParameter& parameter : info.parameters)
    for (const auto& [gid, gname] : groups)
      if (gid == parameter.group_id) {
        parameter.group = gname;
        break;
      }
  return info;
}

// ---- layout resolution ----------------------------------------------------------------------------------

// A numeric scalar (first element), or nullopt when the parameter is absent or not numeric. int16 is read
// unsigned when `unsigned16` (C3D counts).
std::optional<double> scalar(const C3dInfo& info, std::string_view group, std::string_view name,
                             bool unsigned16, const std::string& file) {
  const C3dParameter* p = info.find(group, name);
  if (!p) return std::nullopt;
  if (p->type == -1 || p->numbers.empty())
    throw file_error(file, at_byte(p->offset),
                     std::string(group) + ":" + std::string(name) + " is " +
                         (p->type == -1 ? "text" : "empty") + ", expected a number");
  double v = p->numbers[0];
  if (unsigned16 && p->type == 2 && v < 0) v += 65536.0;
  return v;
}

// Count-like parameter: a finite non-negative whole number.
std::optional<std::int64_t> count(const C3dInfo& info, std::string_view group, std::string_view name,
                                  const std::string& file) {
  const std::optional<double> v = scalar(info, group, name, true, file);
  if (!v) return std::nullopt;
  if (!std::isfinite(*v) || *v < 0 || *v > 2147483647.0 || *v != std::floor(*v))
    throw file_error(file, at_byte(info.find(group, name)->offset),
                     std::string(group) + ":" + std::string(name) + " is " + std::to_string(*v) +
                         ", expected a whole number >= 0");
  return static_cast<std::int64_t>(*v);
}

// TRIAL:ACTUAL_*_FIELD: two unsigned 16-bit words, low then high (c3d.org "The TRIAL group").
std::optional<std::int64_t> trial_field(const C3dInfo& info, std::string_view name) {
  const C3dParameter* p = info.find("TRIAL", name);
  if (!p || p->type != 2 || p->numbers.size() < 2) return std::nullopt;
  auto word = [](double v) { return static_cast<std::int64_t>(v < 0 ? v + 65536.0 : v); };
  return word(p->numbers[0]) + word(p->numbers[1]) * 65536;
}

// Points and their storage: POINT:USED (header word 2 copies it), the sign of POINT:SCALE (header words 7-8
// copy it: < 0 float, > 0 scaled int16) and POINT:RATE.
void resolve_points(C3dInfo& info, const std::string& file) {
  const std::optional<std::int64_t> used = count(info, "POINT", "USED", file);
  if (used && *used != info.header_points)
    throw file_error(file, at_byte(info.find("POINT", "USED")->offset),
                     "POINT:USED is " + std::to_string(*used) + " but header word 2 says " +
                         std::to_string(info.header_points) + " points; they must agree");
  info.points = static_cast<int>(used.value_or(info.header_points));

  const std::optional<double> point_scale = scalar(info, "POINT", "SCALE", false, file);
  const double scale = point_scale.value_or(info.header_scale);
  if (!std::isfinite(scale) || scale == 0)
    throw file_error(file, point_scale ? at_byte(info.find("POINT", "SCALE")->offset) : at_byte(12),
                     "POINT:SCALE is " + std::to_string(scale) +
                         ", expected a non-zero number (< 0: float storage, > 0: scaled int16)");
  if (point_scale && std::isfinite(info.header_scale) && info.header_scale != 0 &&
      (info.header_scale < 0) != (scale < 0))
    throw file_error(file, at_byte(12),
                     "header scale " + std::to_string(info.header_scale) + " and POINT:SCALE " +
                         std::to_string(scale) + " disagree on the storage (their signs differ)");
  info.scale = static_cast<float>(scale);
  info.float_storage = scale < 0;

  const std::optional<double> rate = scalar(info, "POINT", "RATE", false, file);
  info.rate_hz = rate.value_or(info.header_rate);
  if (!std::isfinite(info.rate_hz) || info.rate_hz <= 0)
    throw file_error(file, rate ? at_byte(info.find("POINT", "RATE")->offset) : at_byte(20),
                     "POINT:RATE is " + std::to_string(info.rate_hz) + ", expected a frame rate > 0 Hz");
}

// Frames (c3d.org "Reading the frame count"): POINT:FRAMES unless it is 65535, then POINT:LONG_FRAMES or
// the TRIAL fields. Without POINT:FRAMES, the header's raw frame range.
void resolve_frames(C3dInfo& info, const std::string& file) {
  const std::optional<std::int64_t> frames = count(info, "POINT", "FRAMES", file);
  if (!frames) {
    info.frames = info.header_last_frame >= info.header_first_frame
                      ? info.header_last_frame - info.header_first_frame + 1
                      : 0;
    return;
  }
  info.frames = *frames;
  if (*frames != 65535) return;
  const std::optional<std::int64_t> long_frames = count(info, "POINT", "LONG_FRAMES", file);
  const std::optional<std::int64_t> start = trial_field(info, "ACTUAL_START_FIELD");
  const std::optional<std::int64_t> end = trial_field(info, "ACTUAL_END_FIELD");
  if (long_frames) {
    info.frames = *long_frames;
  } else if (start && end) {
    if (*end < *start)
      throw file_error(file, at_byte(info.find("TRIAL", "ACTUAL_END_FIELD")->offset),
                       "TRIAL:ACTUAL_END_FIELD " + std::to_string(*end) +
                           " is before TRIAL:ACTUAL_START_FIELD " + std::to_string(*start));
    info.frames = *end - *start + 1;
  }
}

// Analog values after the points in each frame: channels (ANALOG:USED) × samples per frame (ANALOG:RATE /
// POINT:RATE, or header word 10). Without ANALOG:USED, header word 3 (their product).
void resolve_analog(C3dInfo& info, const std::string& file) {
  const std::optional<std::int64_t> channels = count(info, "ANALOG", "USED", file);
  if (!channels) {
    info.analog_values_per_frame = info.header_analog_values_per_frame;
    return;
  }
  std::int64_t samples = info.header_analog_samples_per_frame;
  const std::optional<double> analog_rate = scalar(info, "ANALOG", "RATE", false, file);
  if (*channels > 0 && analog_rate && std::isfinite(*analog_rate) && *analog_rate > 0) {
    const double ratio = *analog_rate / info.rate_hz;
    if (std::abs(ratio - std::round(ratio)) > 1e-3 || ratio > 65535)
      throw file_error(file, at_byte(info.find("ANALOG", "RATE")->offset),
                       "ANALOG:RATE " + std::to_string(*analog_rate) +
                           " is not a whole multiple of POINT:RATE " + std::to_string(info.rate_hz));
    samples = static_cast<std::int64_t>(std::round(ratio));
    if (info.header_analog_samples_per_frame != 0 && samples != info.header_analog_samples_per_frame)
      throw file_error(file, at_byte(18),
                       "header word 10 says " + std::to_string(info.header_analog_samples_per_frame) +
                           " analog samples per frame, ANALOG:RATE / POINT:RATE says " +
                           std::to_string(samples));
  }
  const std::int64_t values = *channels * samples;
  if (values > 0xFFFFFF)
    throw file_error(file, at_byte(info.find("ANALOG", "USED")->offset),
                     "ANALOG:USED × samples per frame = " + std::to_string(values) + " is absurd");
  info.analog_values_per_frame = static_cast<int>(values);
}

// Data start: POINT:DATA_START, which header word 9 copies; then the data must be in the file (checked
// before anything is allocated from these counts).
void resolve_data(C3dInfo& info, const std::string& file) {
  const std::optional<std::int64_t> data_start = count(info, "POINT", "DATA_START", file);
  if (data_start && *data_start != info.header_data_start)
    throw file_error(file, at_byte(info.find("POINT", "DATA_START")->offset),
                     "POINT:DATA_START is " + std::to_string(*data_start) + " but header word 9 says " +
                         std::to_string(info.header_data_start) + "; they must agree");
  info.data_start = static_cast<int>(data_start.value_or(info.header_data_start));
  if (info.data_start <= info.parameter_block)
    throw file_error(file, at_byte(16),
                     "DATA_START is block " + std::to_string(info.data_start) +
                         ", expected a block after the parameter section (block " +
                         std::to_string(info.parameter_block) + ")");
  info.data_offset = (static_cast<std::size_t>(info.data_start) - 1) * kBlock;

  const std::uint64_t value_size = info.float_storage ? 4 : 2;
  const std::uint64_t frame_bytes =
      (4 * static_cast<std::uint64_t>(info.points) + static_cast<std::uint64_t>(info.analog_values_per_frame)) *
      value_size;
  const std::uint64_t frames_u = static_cast<std::uint64_t>(info.frames);
  if (frames_u > 0 && frame_bytes > 0 && info.data_offset >= info.file_size)
    throw file_error(file, at_byte(16),
                     "DATA_START block " + std::to_string(info.data_start) + " (byte " +
                         std::to_string(info.data_offset) + ") is beyond the end of the file (" +
                         std::to_string(info.file_size) + " bytes)");
  const std::uint64_t available = info.file_size > info.data_offset ? info.file_size - info.data_offset : 0;
  // frames_u <= 2^31 and frame_bytes < 2^40, so the product cannot overflow 64 bits.
  if (frame_bytes > 0 && frames_u * frame_bytes > available)
    throw file_error(file, at_byte(info.data_offset),
                     "truncated or wrong counts: " + std::to_string(info.frames) + " frames × " +
                         std::to_string(info.points) + " points (+ " +
                         std::to_string(info.analog_values_per_frame) + " analog values) × " +
                         std::to_string(value_size) + " bytes need " + std::to_string(frames_u * frame_bytes) +
                         " bytes of data, the file has " + std::to_string(available) + " after DATA_START");
}

// The layout the data section is read with, from the parameters (the header's copies where they are
// absent), checked against each other and against the file's size.
void resolve_layout(C3dInfo& info, const std::string& file) {
  resolve_points(info, file);
  resolve_frames(info, file);
  resolve_analog(info, file);
  if (const C3dParameter* units = info.find("POINT", "UNITS"); units && !units->strings.empty())
    info.units = units->strings[0];
  resolve_data(info, file);
}

float units_to_mm(const C3dInfo& info, const std::string& file) {
  const std::string& u = info.units;
  if (u.empty() || iequals(u, "mm")) return 1.0f;
  if (iequals(u, "cm")) return 10.0f;
  if (iequals(u, "m")) return 1000.0f;
  throw file_error(file, at_byte(info.find("POINT", "UNITS")->offset),
                   "POINT:UNITS is \"" + u + "\", expected \"mm\", \"cm\" or \"m\"");
}

std::vector<std::string> point_labels(const C3dInfo& info, const std::string& file) {
  std::vector<std::string> labels;
  const C3dParameter* first = info.find("POINT", "LABELS");
  if (first) {
    labels = first->strings;
    for (int k = 2;; ++k) {
      const C3dParameter* more = info.find("POINT", "LABELS" + std::to_string(k));
      if (!more) break;
      labels.insert(labels.end(), more->strings.begin(), more->strings.end());
    }
  }
  if (labels.size() < static_cast<std::size_t>(info.points))
    throw file_error(file, first ? at_byte(first->offset) : std::string(),
                     "POINT:LABELS (with LABELS2, …) holds " + std::to_string(labels.size()) +
                         " labels, expected one for each of the " + std::to_string(info.points) + " points");
  labels.resize(static_cast<std::size_t>(info.points));  // extra labels name unused slots
  return labels;
}

// Frames [t0, t1) from `chunk`, which holds them contiguously starting at file byte `chunk_offset`. Per
// frame, per point: 4 values. Templated so the inner loop has no branches on format.
template <C3dProcessor P, bool kFloat>
void decode_points(const unsigned char* chunk, std::size_t chunk_offset, int t0, int t1, const C3dInfo& info,
                   float factor, MarkerSequence& out, const std::string& file) {
  constexpr std::size_t value_size = kFloat ? 4 : 2;
  const std::size_t frame_bytes =
      (4 * static_cast<std::size_t>(info.points) + static_cast<std::size_t>(info.analog_values_per_frame)) *
      value_size;
  const float int_scale = info.scale * factor;
  const int n = info.points;
  for (int t = t0; t < t1; ++t) {
    const std::size_t in_chunk = static_cast<std::size_t>(t - t0) * frame_bytes;
    const unsigned char* frame = chunk + in_chunk;
    float* row = out.positions.row(t).data();
    std::uint8_t* seen = out.observed.row(t).data();
    for (int m = 0; m < n; ++m) {
      const unsigned char* p = frame + static_cast<std::size_t>(m) * 4 * value_size;
      float xyz[3];
      bool missing;
      if constexpr (kFloat) {
        const float residual = c3d::decode_f32(p + 12, P);
        if (std::isnan(residual))
          throw file_error(file, at_byte(chunk_offset + in_chunk + static_cast<std::size_t>(m) * 16 + 12),
                           "residual of point " + std::to_string(m + 1) + " in frame " + std::to_string(t + 1) +
                               " is NaN, expected a number (< 0 = missing)");
        missing = residual < 0;
        if (!missing)
          for (int c = 0; c < 3; ++c) xyz[c] = c3d::decode_f32(p + 4 * c, P) * factor;
      } else {
        missing = c3d::decode_i16(p + 6, P) < 0;
        if (!missing)
          for (int c = 0; c < 3; ++c) xyz[c] = static_cast<float>(c3d::decode_i16(p + 2 * c, P)) * int_scale;
      }
      if (missing) continue;  // positions and observed were zeroed by with_size
      if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
        throw file_error(file, at_byte(chunk_offset + in_chunk + static_cast<std::size_t>(m) * 4 * value_size),
                         "point " + std::to_string(m + 1) + " (" + out.labels[static_cast<std::size_t>(m)] +
                             ") in frame " + std::to_string(t + 1) +
                             " is marked valid but has a NaN or infinite coordinate");
      row[3 * m] = xyz[0];
      row[3 * m + 1] = xyz[1];
      row[3 * m + 2] = xyz[2];
      seen[m] = 1;
    }
  }
}

template <C3dProcessor P>
void decode_points_for(const unsigned char* chunk, std::size_t chunk_offset, int t0, int t1, const C3dInfo& info,
                       float factor, MarkerSequence& out, const std::string& file) {
  if (info.float_storage) decode_points<P, true>(chunk, chunk_offset, t0, t1, info, factor, out, file);
  else decode_points<P, false>(chunk, chunk_offset, t0, t1, info, factor, out, file);
}

// ---- writing --------------------------------------------------------------------------------------------

void put_u16(std::vector<unsigned char>& out, std::uint16_t v) {
  out.push_back(static_cast<unsigned char>(v & 0xFF));
  out.push_back(static_cast<unsigned char>(v >> 8));
}
void put_f32(std::vector<unsigned char>& out, float v) {
  const auto bits = std::bit_cast<std::uint32_t>(v);
  for (int b = 0; b < 4; ++b) out.push_back(static_cast<unsigned char>(bits >> (8 * b)));
}
void set_u16(unsigned char* p, std::uint16_t v) {
  p[0] = static_cast<unsigned char>(v & 0xFF);
  p[1] = static_cast<unsigned char>(v >> 8);
}
void set_f32(unsigned char* p, float v) {
  const auto bits = std::bit_cast<std::uint32_t>(v);
  for (int b = 0; b < 4; ++b) p[b] = static_cast<unsigned char>(bits >> (8 * b));
}

// Group and parameter records, Intel byte order. Each record's next-offset counts from the offset field to
// the next record; the last one is set to 0 by finish().
class ParameterWriter {
 public:
  void group(int id, std::string_view name, std::string_view description) {
    begin(false, -id, name);
    bytes_.push_back(static_cast<unsigned char>(description.size()));
    bytes_.insert(bytes_.end(), description.begin(), description.end());
    end();
  }
  void int16(int group_id, std::string_view name, bool locked, std::span<const std::uint16_t> values,
             bool array, std::string_view description) {
    begin(locked, group_id, name);
    bytes_.push_back(2);
    dims(array ? std::vector<int>{static_cast<int>(values.size())} : std::vector<int>{});
    for (std::uint16_t v : values) put_u16(bytes_, v);
    describe(description);
  }
  void float32(int group_id, std::string_view name, bool locked, float value, std::string_view description) {
    begin(locked, group_id, name);
    bytes_.push_back(4);
    dims({});
    put_f32(bytes_, value);
    describe(description);
  }
  // One string (dims [length]) or, with `array`, strings padded to the longest (dims [width, count]).
  void text(int group_id, std::string_view name, const std::vector<std::string>& strings, bool array,
            std::string_view description) {
    std::size_t width = 1;
    for (const std::string& s : strings) width = std::max(width, s.size());
    begin(false, group_id, name);
    bytes_.push_back(static_cast<unsigned char>(static_cast<std::int8_t>(-1)));
    if (array) dims({static_cast<int>(width), static_cast<int>(strings.size())});
    else dims({static_cast<int>(width)});
    for (const std::string& s : strings) {
      bytes_.insert(bytes_.end(), s.begin(), s.end());
      bytes_.insert(bytes_.end(), width - s.size(), ' ');
    }
    describe(description);
  }
  std::vector<unsigned char> finish() {
    if (last_offset_field_ != kNone) set_u16(&bytes_[last_offset_field_], 0);
    return std::move(bytes_);
  }

 private:
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  void begin(bool locked, int id, std::string_view name) {
    const int length = static_cast<int>(name.size());
    bytes_.push_back(static_cast<unsigned char>(static_cast<std::int8_t>(locked ? -length : length)));
    bytes_.push_back(static_cast<unsigned char>(static_cast<std::int8_t>(id)));
    bytes_.insert(bytes_.end(), name.begin(), name.end());
    offset_field_ = bytes_.size();
    put_u16(bytes_, 0);
  }
  void dims(const std::vector<int>& d) {
    bytes_.push_back(static_cast<unsigned char>(d.size()));
    for (int v : d) bytes_.push_back(static_cast<unsigned char>(v));
  }
  void describe(std::string_view description) {
    bytes_.push_back(static_cast<unsigned char>(description.size()));
    bytes_.insert(bytes_.end(), description.begin(), description.end());
    end();
  }
  void end() {
    const std::size_t next = bytes_.size() - offset_field_;
    if (next > 0xFFFF) throw Error("C3D parameter record too large (" + std::to_string(next) + " bytes)");
    set_u16(&bytes_[offset_field_], static_cast<std::uint16_t>(next));
    last_offset_field_ = offset_field_;
  }
  std::vector<unsigned char> bytes_;
  std::size_t offset_field_ = 0;
  std::size_t last_offset_field_ = kNone;
};

}  // namespace

const C3dParameter* C3dInfo::find(std::string_view group, std::string_view name) const {
  for (const C3dParameter& p : parameters)
    if (iequals(p.group, group) && iequals(p.name, name)) return &p;
  return nullptr;
}

namespace {
// The parameters and the resolved layout of an open file (checks frames × frame size against its size).
C3dInfo read_layout(const OpenC3d& f, const std::string& file) {
  C3dInfo info = parse_c3d(Bytes(reinterpret_cast<const unsigned char*>(f.prefix.data()), f.prefix.size()), f.size,
                           file);
  resolve_layout(info, file);
  return info;
}
}  // namespace

C3dInfo inspect_c3d(const std::filesystem::path& path) {
  return read_layout(open_c3d(path), path.string());
}

MarkerSequence read_c3d(const std::filesystem::path& path) {
  const std::string file = path.string();
  OpenC3d f = open_c3d(path);
  const C3dInfo info = read_layout(f, file);
  const float factor = units_to_mm(info, file);
  if (info.frames > std::numeric_limits<int>::max())
    throw file_error(file, at_byte(info.data_offset),
                     std::to_string(info.frames) + " frames is more than this program can hold");
  const int frames = static_cast<int>(info.frames);
  MarkerSequence out = MarkerSequence::with_size(frames, point_labels(info, file), info.rate_hz);

  const std::size_t frame_bytes =
      (4 * static_cast<std::size_t>(info.points) + static_cast<std::size_t>(info.analog_values_per_frame)) *
      (info.float_storage ? 4 : 2);
  if (frame_bytes == 0 || frames == 0) return out;
  const int chunk_frames = static_cast<int>(std::max<std::size_t>(1, (std::size_t{4} << 20) / frame_bytes));
  std::string chunk(static_cast<std::size_t>(std::min(chunk_frames, frames)) * frame_bytes, '\0');
  f.in.seekg(static_cast<std::streamoff>(info.data_offset));
  for (int t0 = 0; t0 < frames; t0 += chunk_frames) {
    const int t1 = std::min(frames, t0 + chunk_frames);
    const std::size_t offset = info.data_offset + static_cast<std::size_t>(t0) * frame_bytes;
    const std::size_t length = static_cast<std::size_t>(t1 - t0) * frame_bytes;
    if (!f.in.read(chunk.data(), static_cast<std::streamsize>(length)))
      throw file_error(file, at_byte(offset), "cannot read the data section (file changed while reading?)");
    const auto* p = reinterpret_cast<const unsigned char*>(chunk.data());
    switch (info.processor) {
      case C3dProcessor::Intel: decode_points_for<C3dProcessor::Intel>(p, offset, t0, t1, info, factor, out, file); break;
      case C3dProcessor::Dec: decode_points_for<C3dProcessor::Dec>(p, offset, t0, t1, info, factor, out, file); break;
      case C3dProcessor::Mips: decode_points_for<C3dProcessor::Mips>(p, offset, t0, t1, info, factor, out, file); break;
    }
  }
  return out;
}

namespace {

// What write_c3d refuses before writing anything: inconsistent sizes, more markers or longer labels than
// C3D holds, a bad rate, a non-finite observed coordinate. Returns the largest coordinate magnitude.
float check_writable(const MarkerSequence& markers, const std::string& file) {
  const int n = markers.marker_count();
  const int frames = markers.frame_count();
  if (markers.positions.cols() != 3 * n || markers.observed.cols() != n || markers.observed.rows() != frames)
    throw Error(file + ": cannot write C3D: the marker sequence's sizes disagree (" + std::to_string(n) +
                " labels, positions " + std::to_string(markers.positions.rows()) + "×" +
                std::to_string(markers.positions.cols()) + ", observed " + std::to_string(markers.observed.rows()) +
                "×" + std::to_string(markers.observed.cols()) + ")");
  if (n > 65535) throw Error(file + ": cannot write C3D: " + std::to_string(n) + " markers, at most 65535");
  if (!std::isfinite(markers.rate_hz) || markers.rate_hz <= 0)
    throw Error(file + ": cannot write C3D: rate " + std::to_string(markers.rate_hz) + " Hz, expected > 0");
  for (const std::string& label : markers.labels)
    if (label.size() > 255)
      throw Error(file + ": cannot write C3D: label \"" + label.substr(0, 40) +
                  "…\" is longer than 255 bytes");
  float max_abs = 0;
  for (int t = 0; t < frames; ++t)
    for (int m = 0; m < n; ++m) {
      if (!markers.observed(t, m)) continue;
      for (int c = 0; c < 3; ++c) {
        const float v = markers.positions(t, 3 * m + c);
        if (!std::isfinite(v))
          throw Error(file + ": cannot write C3D: marker " + markers.labels[static_cast<std::size_t>(m)] +
                      " in frame " + std::to_string(t + 1) + " is observed but not finite");
        max_abs = std::max(max_abs, std::abs(v));
      }
    }
  return max_abs;
}

// POINT:SCALE: negative for float storage (the largest magnitude sets it), the int16 step otherwise.
float point_scale(const C3dWriteOptions& options, float max_abs, const std::string& file) {
  if (options.storage == C3dStorage::Float) return max_abs > 0 ? -(max_abs / 32000.0f) : -0.01f;
  const float scale = options.int16_scale;
  if (!std::isfinite(scale) || scale <= 0)
    throw Error(file + ": cannot write C3D: int16 scale " + std::to_string(scale) + ", expected > 0");
  if (max_abs / scale > 32767.0f)
    throw Error(file + ": cannot write C3D: a coordinate of " + std::to_string(max_abs) +
                " mm does not fit in int16 at " + std::to_string(scale) +
                " mm per step; use a larger int16_scale or float storage");
  return scale;
}

// The group and parameter records. DATA_START depends on the section's size, which does not depend on
// DATA_START's value (so the caller builds them twice).
std::vector<unsigned char> c3d_parameters(const MarkerSequence& markers, float scale, int data_start) {
  const int n = markers.marker_count();
  const int frames = markers.frame_count();
  const bool long_frames = frames >= 65535;
  ParameterWriter w;
  w.group(1, "POINT", "3-D point parameters");
  const std::uint16_t used = static_cast<std::uint16_t>(n);
  w.int16(1, "USED", true, std::span(&used, 1), false, "Number of 3-D points");
  w.float32(1, "SCALE", true, scale, "3-D scale factor (negative: float storage)");
  w.float32(1, "RATE", true, static_cast<float>(markers.rate_hz), "3-D frame rate (Hz)");
  const std::uint16_t start = static_cast<std::uint16_t>(data_start);
  w.int16(1, "DATA_START", true, std::span(&start, 1), false, "Block number of the 3-D data");
  if (!long_frames) {
    const std::uint16_t f = static_cast<std::uint16_t>(frames);
    w.int16(1, "FRAMES", true, std::span(&f, 1), false, "Number of frames");
  } else {
    w.float32(1, "FRAMES", true, static_cast<float>(frames), "Number of frames");
    w.float32(1, "LONG_FRAMES", true, static_cast<float>(frames), "Number of frames");
  }
  w.text(1, "UNITS", {"mm"}, false, "Units of the 3-D coordinates");
  for (int chunk = 0; chunk == 0 || chunk * 255 < n; ++chunk) {
    const auto first = markers.labels.begin() + std::min(n, chunk * 255);
    const auto last = markers.labels.begin() + std::min(n, chunk * 255 + 255);
    w.text(1, chunk == 0 ? "LABELS" : "LABELS" + std::to_string(chunk + 1),
           std::vector<std::string>(first, last), true, "Point labels");
  }
  w.group(2, "ANALOG", "Analog data parameters");
  const std::uint16_t zero = 0;
  w.int16(2, "USED", true, std::span(&zero, 1), false, "Number of analog channels");
  w.group(3, "FORCE_PLATFORM", "Force platform parameters");
  w.int16(3, "USED", true, std::span(&zero, 1), false, "Number of force platforms");
  if (long_frames) {
    w.group(4, "TRIAL", "Trial frame range");
    const std::uint16_t start_field[2] = {1, 0};
    const std::uint16_t end_field[2] = {static_cast<std::uint16_t>(frames & 0xFFFF),
                                        static_cast<std::uint16_t>(frames >> 16)};
    w.int16(4, "ACTUAL_START_FIELD", true, start_field, true, "First frame (low word, high word)");
    w.int16(4, "ACTUAL_END_FIELD", true, end_field, true, "Last frame (low word, high word)");
  }
  return w.finish();
}

// Everything before the data: the header (block 1) and the parameter section (block 2…), data_start − 1
// blocks.
std::vector<unsigned char> c3d_head(const MarkerSequence& markers, float scale, int data_start,
                                    std::size_t parameter_blocks, const std::vector<unsigned char>& records) {
  std::vector<unsigned char> head(static_cast<std::size_t>(data_start - 1) * kBlock, 0);
  head[0] = 2;
  head[1] = kKey;
  set_u16(&head[2], static_cast<std::uint16_t>(markers.marker_count()));
  set_u16(&head[4], 0);
  set_u16(&head[6], 1);
  set_u16(&head[8], static_cast<std::uint16_t>(std::min(markers.frame_count(), 65535)));
  set_u16(&head[10], 0);
  set_f32(&head[12], scale);
  set_u16(&head[16], static_cast<std::uint16_t>(data_start));
  set_u16(&head[18], 0);
  set_f32(&head[20], static_cast<float>(markers.rate_hz));
  head[kBlock + 0] = 0x01;
  head[kBlock + 1] = kKey;
  head[kBlock + 2] = static_cast<unsigned char>(parameter_blocks);
  head[kBlock + 3] = static_cast<unsigned char>(C3dProcessor::Intel);
  std::memcpy(&head[kBlock + 4], records.data(), records.size());
  return head;
}

// Frames [t0, t1) encoded at p (x, y, z, residual per point: residual 0 = seen, −1 = missing); returns the
// end of what was written.
unsigned char* encode_frames(const MarkerSequence& markers, int t0, int t1, bool use_float, float scale,
                             unsigned char* p) {
  const int n = markers.marker_count();
  for (int t = t0; t < t1; ++t) {
    const float* row = markers.positions.row(t).data();
    for (int m = 0; m < n; ++m) {
      const bool seen = markers.observed(t, m) != 0;
      if (use_float) {
        for (int c = 0; c < 3; ++c) set_f32(p + 4 * c, seen ? row[3 * m + c] : 0.0f);
        set_f32(p + 12, seen ? 0.0f : -1.0f);
        p += 16;
      } else {
        for (int c = 0; c < 3; ++c) {
          const long v = seen ? std::lround(row[3 * m + c] / scale) : 0;
          set_u16(p + 2 * c, static_cast<std::uint16_t>(static_cast<std::int16_t>(v)));
        }
        set_u16(p + 6, static_cast<std::uint16_t>(static_cast<std::int16_t>(seen ? 0 : -1)));
        p += 8;
      }
    }
  }
  return p;
}

}  // namespace

void write_c3d(const std::filesystem::path& path, const MarkerSequence& markers,
               const C3dWriteOptions& options) {
  const std::string file = path.string();
  const float scale = point_scale(options, check_writable(markers, file), file);
  const bool use_float = options.storage == C3dStorage::Float;
  const std::size_t parameter_bytes = 4 + c3d_parameters(markers, scale, 0).size();
  const std::size_t parameter_blocks = (parameter_bytes + kBlock - 1) / kBlock;
  if (parameter_blocks > 255)
    throw Error(file + ": cannot write C3D: the parameters need " + std::to_string(parameter_blocks) +
                " blocks, at most 255 (too many or too long labels)");
  const int data_start = 2 + static_cast<int>(parameter_blocks);
  const std::vector<unsigned char> head =
      c3d_head(markers, scale, data_start, parameter_blocks, c3d_parameters(markers, scale, data_start));

  // Data, streamed in chunks of frames so memory stays small; the file is padded to whole blocks.
  const int frames = markers.frame_count();
  const std::size_t frame_bytes = static_cast<std::size_t>(markers.marker_count()) * 4 * (use_float ? 4 : 2);
  AtomicFile atomic(path);
  std::FILE* out = std::fopen(atomic.temp_path().c_str(), "wb");
  if (!out) throw Error(file + ": cannot write: " + std::strerror(errno));
  bool ok = std::fwrite(head.data(), 1, head.size(), out) == head.size();
  const int chunk_frames = static_cast<int>(std::max<std::size_t>(1, (std::size_t{4} << 20) / std::max<std::size_t>(frame_bytes, 1)));
  std::vector<unsigned char> chunk(static_cast<std::size_t>(std::min(chunk_frames, std::max(frames, 1))) * frame_bytes);
  for (int t0 = 0; ok && t0 < frames; t0 += chunk_frames) {
    const unsigned char* end =
        encode_frames(markers, t0, std::min(frames, t0 + chunk_frames), use_float, scale, chunk.data());
    const std::size_t length = static_cast<std::size_t>(end - chunk.data());
    ok = std::fwrite(chunk.data(), 1, length, out) == length;
  }
  const std::size_t data_bytes = static_cast<std::size_t>(frames) * frame_bytes;
  const std::size_t padding = (kBlock - data_bytes % kBlock) % kBlock;
  const std::vector<unsigned char> zeros(padding, 0);
  if (ok && padding) ok = std::fwrite(zeros.data(), 1, padding, out) == padding;
  ok = ok && std::fflush(out) == 0;
  const int saved_errno = errno;
  ok = std::fclose(out) == 0 && ok;
  if (!ok) throw Error(file + ": cannot write: " + std::strerror(saved_errno));
  atomic.commit();
}

}  // namespace dh
