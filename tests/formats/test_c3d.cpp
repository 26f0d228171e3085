// C3D reading against byte-level fixtures built here straight from "The C3D File Format User Guide"
// (c3d.org), independently of our writer: header words, parameter records (name length, negative = locked;
// group id, negative = group; name; next-record offset; type; dimensions; data; description), data frames
// (x, y, z, residual per point, then analog values), for each processor type (Intel 84, DEC 85, MIPS 86)
// and both storages. The writer is checked against the same specification byte by byte, then round trip.
// Every bad-input case must throw dh::Error naming the file and the byte offset.
#include <doctest/doctest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "common/error.h"
#include "formats/c3d.h"
#include "formats/marker_io.h"

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

namespace {

constexpr int kIntel = 84, kDec = 85, kMips = 86;
const float kNaN = std::numeric_limits<float>::quiet_NaN();

fs::path output_dir() {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "markers_c3d";
  fs::create_directories(dir);
  return dir;
}

fs::path save(const Bytes& bytes, const std::string& name) {
  const fs::path path = output_dir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return path;
}

Bytes load(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

// Numbers in a processor's format. DEC: the IEEE bits of 4·v with the two 16-bit halves swapped
// (F_floating has exponent bias 128 and a hidden 0.1, so the same bits read as IEEE are 4 times too big).
struct Encoder {
  int processor;
  void u16(Bytes& b, std::uint16_t v) const {
    if (processor == kMips) {
      b.push_back(static_cast<std::uint8_t>(v >> 8));
      b.push_back(static_cast<std::uint8_t>(v & 0xFF));
    } else {
      b.push_back(static_cast<std::uint8_t>(v & 0xFF));
      b.push_back(static_cast<std::uint8_t>(v >> 8));
    }
  }
  void i16(Bytes& b, int v) const { u16(b, static_cast<std::uint16_t>(static_cast<std::int16_t>(v))); }
  void f32(Bytes& b, float v) const {
    if (processor == kDec) {
      const std::uint32_t bits = std::bit_cast<std::uint32_t>(v * 4.0f);
      const std::uint8_t le[4] = {static_cast<std::uint8_t>(bits), static_cast<std::uint8_t>(bits >> 8),
                                  static_cast<std::uint8_t>(bits >> 16), static_cast<std::uint8_t>(bits >> 24)};
      b.insert(b.end(), {le[2], le[3], le[0], le[1]});
    } else {
      const std::uint32_t bits = std::bit_cast<std::uint32_t>(v);
      for (int k = 0; k < 4; ++k) {
        const int shift = processor == kMips ? 24 - 8 * k : 8 * k;
        b.push_back(static_cast<std::uint8_t>(bits >> shift));
      }
    }
  }
  void set_u16(Bytes& b, std::size_t at, std::uint16_t v) const {
    Bytes t;
    u16(t, v);
    std::memcpy(&b[at], t.data(), 2);
  }
  void set_f32(Bytes& b, std::size_t at, float v) const {
    Bytes t;
    f32(t, v);
    std::memcpy(&b[at], t.data(), 4);
  }
};

// Group and parameter records. finish() fills each next-record offset (counted from the offset field) and
// sets the last one to 0.
struct Records {
  Encoder enc;
  Bytes bytes;
  std::vector<std::size_t> starts, offset_fields;

  void begin(int name_length_byte, int id, const std::string& name) {
    starts.push_back(bytes.size());
    bytes.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(name_length_byte)));
    bytes.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(id)));
    bytes.insert(bytes.end(), name.begin(), name.end());
    offset_fields.push_back(bytes.size());
    bytes.insert(bytes.end(), {0, 0});
  }
  void describe(const std::string& d) {
    bytes.push_back(static_cast<std::uint8_t>(d.size()));
    bytes.insert(bytes.end(), d.begin(), d.end());
  }
  void group(int id, const std::string& name) {
    begin(static_cast<int>(name.size()), -id, name);
    describe("a group");
  }
  void param(int gid, const std::string& name, int type, std::vector<int> dims, const Bytes& data,
             bool locked = false) {
    const int length = static_cast<int>(name.size());
    begin(locked ? -length : length, gid, name);
    bytes.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(type)));
    bytes.push_back(static_cast<std::uint8_t>(dims.size()));
    for (int d : dims) bytes.push_back(static_cast<std::uint8_t>(d));
    bytes.insert(bytes.end(), data.begin(), data.end());
    describe("param");
  }
  void int16(int gid, const std::string& name, std::vector<int> values, bool array = false) {
    Bytes d;
    for (int v : values) enc.i16(d, v);
    param(gid, name, 2, array ? std::vector<int>{static_cast<int>(values.size())} : std::vector<int>{}, d, true);
  }
  void float32(int gid, const std::string& name, float v) {
    Bytes d;
    enc.f32(d, v);
    param(gid, name, 4, {}, d, true);
  }
  void text(int gid, const std::string& name, const std::string& s) {
    param(gid, name, -1, {static_cast<int>(s.size())}, Bytes(s.begin(), s.end()));
  }
  void texts(int gid, const std::string& name, const std::vector<std::string>& strings, int width) {
    Bytes d;
    for (std::string s : strings) {
      s.resize(static_cast<std::size_t>(width), ' ');
      d.insert(d.end(), s.begin(), s.end());
    }
    param(gid, name, -1, {width, static_cast<int>(strings.size())}, d);
  }
  Bytes finish() {
    for (std::size_t i = 0; i < starts.size(); ++i) {
      const std::size_t next = i + 1 < starts.size() ? starts[i + 1] - offset_fields[i] : 0;
      enc.set_u16(bytes, offset_fields[i], static_cast<std::uint16_t>(next));
    }
    return bytes;
  }
};

enum class FramesAs { Int16, Float, Trial65535, LongFrames65535, Absent };

// A minimal C3D file: header block, parameter section from block 2, data.
struct Fixture {
  int processor = kIntel;
  bool float_storage = true;
  float scale = -0.1f;  // POINT:SCALE and header words 7-8
  float rate = 100.0f;
  std::vector<std::string> labels;
  int frames = 0;
  std::vector<std::array<float, 4>> points;  // frames × labels.size(): x, y, z, residual (stored values)
  int analog_channels = 0, analog_samples = 0;
  std::string units = "mm";
  FramesAs frames_as = FramesAs::Int16;
  int declared_frames = -1;  // -1: frames
  int header_points = -1;    // -1: labels.size()
  bool group_last = false;   // POINT group record after its parameters (allowed by the spec)
  int label_width = 4;
  int labels_written = -1;   // -1: all labels in POINT:LABELS…

  Bytes parameters(int data_start) const {
    Records r{Encoder{processor}, {}, {}, {}};
    const int n = static_cast<int>(labels.size());
    const int f = declared_frames >= 0 ? declared_frames : frames;
    const int written = labels_written >= 0 ? labels_written : n;
    if (!group_last) r.group(1, "POINT");
    r.int16(1, "USED", {n});
    r.float32(1, "SCALE", scale);
    r.float32(1, "RATE", rate);
    r.int16(1, "DATA_START", {data_start});
    switch (frames_as) {
      case FramesAs::Int16: r.int16(1, "FRAMES", {f}); break;
      case FramesAs::Float: r.float32(1, "FRAMES", static_cast<float>(f)); break;
      case FramesAs::Trial65535: r.int16(1, "FRAMES", {65535}); break;
      case FramesAs::LongFrames65535:
        r.int16(1, "FRAMES", {65535});
        r.float32(1, "LONG_FRAMES", static_cast<float>(f));
        break;
      case FramesAs::Absent: break;
    }
    r.text(1, "UNITS", units);
    for (int chunk = 0; chunk * 255 < written || chunk == 0; ++chunk) {
      const std::vector<std::string> part(labels.begin() + std::min(written, chunk * 255),
                                          labels.begin() + std::min(written, chunk * 255 + 255));
      r.texts(1, chunk == 0 ? "LABELS" : "LABELS" + std::to_string(chunk + 1), part, label_width);
    }
    if (group_last) r.group(1, "POINT");
    r.group(2, "ANALOG");
    r.int16(2, "USED", {analog_channels});
    r.float32(2, "RATE", rate * static_cast<float>(std::max(analog_samples, 1)));
    if (frames_as == FramesAs::Trial65535) {
      r.group(3, "TRIAL");
      r.int16(3, "ACTUAL_START_FIELD", {1, 0}, true);
      r.int16(3, "ACTUAL_END_FIELD", {f & 0xFFFF, f >> 16}, true);
    }
    return r.finish();
  }

  Bytes build() const {
    const Encoder e{processor};
    const std::size_t param_size = 4 + parameters(0).size();
    const int blocks = static_cast<int>((param_size + 511) / 512);
    const int data_start = 2 + blocks;
    const int n = static_cast<int>(labels.size());
    const int f = declared_frames >= 0 ? declared_frames : frames;

    Bytes file(512, 0);
    file[0] = 2;
    file[1] = 0x50;
    e.set_u16(file, 2, static_cast<std::uint16_t>(header_points >= 0 ? header_points : n));  // word 2
    e.set_u16(file, 4, static_cast<std::uint16_t>(analog_channels * analog_samples));         // word 3
    e.set_u16(file, 6, 1);                                                                     // word 4
    e.set_u16(file, 8, static_cast<std::uint16_t>(std::min(f, 65535)));                        // word 5
    e.set_f32(file, 12, scale);                                                                // words 7-8
    e.set_u16(file, 16, static_cast<std::uint16_t>(data_start));                               // word 9
    e.set_u16(file, 18, static_cast<std::uint16_t>(analog_samples));                           // word 10
    e.set_f32(file, 20, rate);                                                                 // words 11-12

    Bytes section = {0x01, 0x50, static_cast<std::uint8_t>(blocks), static_cast<std::uint8_t>(processor)};
    const Bytes records = parameters(data_start);
    section.insert(section.end(), records.begin(), records.end());
    section.resize(static_cast<std::size_t>(blocks) * 512, 0);
    file.insert(file.end(), section.begin(), section.end());

    for (int t = 0; t < frames; ++t) {
      for (int m = 0; m < n; ++m)
        for (float v : points[static_cast<std::size_t>(t * n + m)]) {
          if (float_storage) e.f32(file, v);
          else e.i16(file, static_cast<int>(v));
        }
      // Analog samples that would corrupt the next frame if skipped wrongly.
      for (int a = 0; a < analog_channels * analog_samples; ++a) {
        if (float_storage) e.f32(file, 777.0f + static_cast<float>(a));
        else e.i16(file, 777 + a);
      }
    }
    return file;
  }
};

// Three markers, three frames, missing markers with garbage coordinates that must be ignored.
Fixture basic_fixture(int processor, bool float_storage) {
  Fixture f;
  f.processor = processor;
  f.float_storage = float_storage;
  f.scale = float_storage ? -0.1f : 0.5f;
  f.rate = 120.0f;
  f.labels = {"LIP1", "LIP2", "HEAD"};
  f.frames = 3;
  const float garbage = float_storage ? kNaN : 1234.0f;
  // int16 storage: stored integers (× 0.5 mm); float: mm. Residuals: 0 (processed), 773 (camera mask 3,
  // residual 5), -1 and -2 (missing: only the sign counts).
  f.points = {
      {10, -20, 30, 0},    {-40, 50, 60, 773}, {1000, 2000, -3000, 0},
      {11, -21, 31, 0},    {garbage, 7, 7, -1}, {1002, 2002, -3002, 773},
      {garbage, 0, 0, -2}, {-42, 52, 62, 0},    {1004, 2004, -3004, 0},
  };
  return f;
}

void check_basic(const dh::MarkerSequence& s, bool float_storage) {
  const float k = float_storage ? 1.0f : 0.5f;
  REQUIRE(s.frame_count() == 3);
  REQUIRE(s.marker_count() == 3);
  CHECK(s.labels == std::vector<std::string>{"LIP1", "LIP2", "HEAD"});
  CHECK(s.rate_hz == doctest::Approx(120.0).epsilon(1e-12));
  CHECK(s.rate_hz == 120.0);
  const int seen[3][3] = {{1, 1, 1}, {1, 0, 1}, {0, 1, 1}};
  for (int t = 0; t < 3; ++t)
    for (int m = 0; m < 3; ++m) CHECK(s.is_observed(t, m) == (seen[t][m] == 1));
  CHECK(s.position(0, 0) == Eigen::Vector3f(10 * k, -20 * k, 30 * k));
  CHECK(s.position(0, 1) == Eigen::Vector3f(-40 * k, 50 * k, 60 * k));
  CHECK(s.position(1, 2) == Eigen::Vector3f(1002 * k, 2002 * k, -3002 * k));
  CHECK(s.position(2, 1) == Eigen::Vector3f(-42 * k, 52 * k, 62 * k));
  CHECK(s.position(2, 2) == Eigen::Vector3f(1004 * k, 2004 * k, -3004 * k));
  CHECK(s.position(1, 1) == Eigen::Vector3f::Zero());  // missing: coordinates ignored, stored as 0
  CHECK(s.position(2, 0) == Eigen::Vector3f::Zero());
}

void check_fixture_reads(int processor, bool float_storage, const std::string& name) {
  const fs::path path = save(basic_fixture(processor, float_storage).build(), name);
  check_basic(dh::read_c3d(path), float_storage);
  const dh::C3dInfo info = dh::inspect_c3d(path);
  CHECK(static_cast<int>(info.processor) == processor);
  CHECK(info.float_storage == float_storage);
  CHECK(info.header_points == 3);
  CHECK(info.header_first_frame == 1);
  CHECK(info.header_last_frame == 3);
  CHECK(info.header_data_start == 3);
  CHECK(info.data_start == 3);
  CHECK(info.header_rate == 120.0f);
  CHECK(info.header_scale == (float_storage ? -0.1f : 0.5f));
  CHECK(info.frames == 3);
  REQUIRE(info.find("POINT", "USED") != nullptr);
  CHECK(info.find("POINT", "USED")->locked);
  CHECK(info.find("point", "scale")->numbers.at(0) == static_cast<double>(float_storage ? -0.1f : 0.5f));
  CHECK(info.find("POINT", "LABELS")->dimensions == std::vector<int>{4, 3});
}

// Expect a dh::Error whose message names the file and contains each fragment.
void check_error(const fs::path& path, std::initializer_list<std::string> fragments) {
  try {
    dh::read_c3d(path);
    FAIL("no error for " << path);
  } catch (const dh::Error& e) {
    const std::string message = e.what();
    INFO(message);
    CHECK(message.find(path.string()) != std::string::npos);
    for (const std::string& fragment : fragments) CHECK(message.find(fragment) != std::string::npos);
  }
}

// "byte N" as the reader's messages name places (built without operator+ on a literal, which trips a GCC 12
// -Wrestrict false positive).
std::string byte_at(std::size_t offset) {
  std::string s = "byte ";
  s += std::to_string(offset);
  return s;
}

std::string numbered(const char* prefix, int n) {
  std::string s = prefix;
  s += std::to_string(n);
  return s;
}

std::size_t find_bytes(const Bytes& hay, const Bytes& needle) {
  for (std::size_t i = 0; i + needle.size() <= hay.size(); ++i)
    if (std::memcmp(&hay[i], needle.data(), needle.size()) == 0) return i;
  return std::string::npos;
}

std::uint16_t le16(const Bytes& b, std::size_t at) { return static_cast<std::uint16_t>(b[at] | b[at + 1] << 8); }
float lef32(const Bytes& b, std::size_t at) {
  std::uint32_t bits = 0;
  for (int k = 0; k < 4; ++k) bits |= static_cast<std::uint32_t>(b[at + static_cast<std::size_t>(k)]) << (8 * k);
  return std::bit_cast<float>(bits);
}

dh::MarkerSequence small_sequence() {
  dh::MarkerSequence s = dh::MarkerSequence::with_size(4, {"A", "LONGNAME", "C"}, 120.0);
  for (int t = 0; t < 4; ++t)
    for (int m = 0; m < 3; ++m) {
      if ((t + m) % 3 == 2) continue;  // some missing
      s.observed(t, m) = 1;
      for (int c = 0; c < 3; ++c) s.positions(t, 3 * m + c) = 0.25f * static_cast<float>(100 * t + 10 * m + c) - 7.0f;
    }
  return s;
}

}  // namespace

// ---- DEC number conversion -------------------------------------------------------------------------------

TEST_CASE("C3D DEC floats: known F_floating bit patterns decode exactly") {
  // 1.0 = 0.5 · 2^1: exponent 129, mantissa 0 → first word 0x4080, stored little-endian.
  const std::uint8_t one[4] = {0x80, 0x40, 0x00, 0x00};
  CHECK(dh::c3d::decode_dec_float(one) == 1.0f);
  // -2.5 = -0.625 · 2^2: sign, exponent 130, mantissa .01 (0.625 = 0.101b) → 0xC120.
  const std::uint8_t minus_two_and_half[4] = {0x20, 0xC1, 0x00, 0x00};
  CHECK(dh::c3d::decode_dec_float(minus_two_and_half) == -2.5f);
  const std::uint8_t zero[4] = {0, 0, 0, 0};
  CHECK(dh::c3d::decode_dec_float(zero) == 0.0f);
  // Mantissa bits in the second word: 1 + 2^-23 (the low word holds the low 16 mantissa bits).
  const std::uint8_t one_plus_ulp[4] = {0x80, 0x40, 0x01, 0x00};
  CHECK(dh::c3d::decode_dec_float(one_plus_ulp) == std::nextafter(1.0f, 2.0f));
  // Tiny exponents land in IEEE subnormals; the value is still exact: exponent 1 → 0.5 · 2^-127.
  const std::uint8_t tiny[4] = {0x80, 0x00, 0x00, 0x00};
  CHECK(dh::c3d::decode_dec_float(tiny) == std::ldexp(1.0f, -128));
  // Encoder used by the fixtures agrees with the hand-made bytes.
  Bytes b;
  Encoder{kDec}.f32(b, -2.5f);
  CHECK(b == Bytes{0x20, 0xC1, 0x00, 0x00});
}

// ---- reading hand-made fixtures ----------------------------------------------------------------------------

TEST_CASE("C3D fixture Intel float: exact positions, missing flags, labels, rate") {
  check_fixture_reads(kIntel, true, "intel_float.c3d");
}
TEST_CASE("C3D fixture Intel int16: exact positions, missing flags, labels, rate") {
  check_fixture_reads(kIntel, false, "intel_int.c3d");
}
TEST_CASE("C3D fixture DEC float: exact positions, missing flags, labels, rate") {
  check_fixture_reads(kDec, true, "dec_float.c3d");
}
TEST_CASE("C3D fixture DEC int16: exact positions, missing flags, labels, rate") {
  check_fixture_reads(kDec, false, "dec_int.c3d");
}
TEST_CASE("C3D fixture MIPS float: exact positions, missing flags, labels, rate") {
  check_fixture_reads(kMips, true, "mips_float.c3d");
}
TEST_CASE("C3D fixture MIPS int16: exact positions, missing flags, labels, rate") {
  check_fixture_reads(kMips, false, "mips_int.c3d");
}

TEST_CASE("C3D fixture: the first bytes are what the User Guide's header layout says") {
  // Anchor the fixture builder itself to literal bytes, so the reader is not only checked against code
  // that could share its mistakes: Intel, 3 points, frames 1..3, scale -0.1, data block 3, 120 Hz.
  const Bytes b = basic_fixture(kIntel, true).build();
  const Bytes header = {0x02, 0x50, 0x03, 0x00, 0x00, 0x00, 0x01, 0x00, 0x03, 0x00, 0x00, 0x00,
                        0xCD, 0xCC, 0xCC, 0xBD, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF0, 0x42};
  CHECK(Bytes(b.begin(), b.begin() + 24) == header);
  // Parameter header, then the POINT group record: name length 5, id -1, "POINT", offset, description.
  const Bytes param_start = {0x01, 0x50, 0x01, 0x54, 0x05, 0xFF, 'P', 'O', 'I', 'N', 'T', 0x0A, 0x00, 0x07};
  CHECK(Bytes(b.begin() + 512, b.begin() + 512 + 14) == param_start);
  // POINT:USED, locked: -4, id 1, "USED", next-record offset 12 (counted from the offset field: itself 2,
  // type 1, dimension count 1, value 2, description length 1, "param" 5), type 2, 0 dimensions, value 3.
  const std::size_t used = find_bytes(b, {0xFC, 0x01, 'U', 'S', 'E', 'D'});
  REQUIRE(used != std::string::npos);
  CHECK(Bytes(b.begin() + static_cast<long>(used) + 6, b.begin() + static_cast<long>(used) + 12) ==
        Bytes{0x0C, 0x00, 0x02, 0x00, 0x03, 0x00});
}

TEST_CASE("C3D fixture: analog samples interleaved with the points are skipped") {
  for (bool float_storage : {true, false}) {
    for (int processor : {kIntel, kDec, kMips}) {
      Fixture f = basic_fixture(processor, float_storage);
      f.analog_channels = 3;
      f.analog_samples = 4;  // ANALOG:RATE = 4 × 120 Hz, header word 10 = 4, word 3 = 12
      const fs::path path = save(f.build(), "analog.c3d");
      INFO("processor " << processor << " float " << float_storage);
      check_basic(dh::read_c3d(path), float_storage);
      CHECK(dh::inspect_c3d(path).analog_values_per_frame == 12);
    }
  }
}

TEST_CASE("C3D fixture: POINT:UNITS cm and m are converted to mm") {
  for (bool float_storage : {true, false}) {
    Fixture f = basic_fixture(kIntel, float_storage);
    f.units = "cm";
    dh::MarkerSequence cm = dh::read_c3d(save(f.build(), "cm.c3d"));
    f.units = std::string(1, 'm');
    dh::MarkerSequence m = dh::read_c3d(save(f.build(), "m.c3d"));
    const float k = float_storage ? 1.0f : 0.5f;
    CHECK(cm.position(0, 2) == Eigen::Vector3f(10000 * k, 20000 * k, -30000 * k));
    CHECK(m.position(0, 2) == Eigen::Vector3f(1e6f * k, 2e6f * k, -3e6f * k));
    CHECK(!cm.is_observed(1, 1));
  }
}

TEST_CASE("C3D fixture: a parameter may precede its group record") {
  Fixture f = basic_fixture(kMips, true);
  f.group_last = true;
  check_basic(dh::read_c3d(save(f.build(), "group_last.c3d")), true);
}

TEST_CASE("C3D fixture: more than 255 markers through POINT:LABELS2 and LABELS3") {
  Fixture f;
  f.processor = kDec;
  f.float_storage = false;
  f.scale = 1.0f;
  f.frames = 2;
  const int n = 600;
  for (int m = 0; m < n; ++m) f.labels.push_back(numbered("M", m));
  for (int t = 0; t < f.frames; ++t)
    for (int m = 0; m < n; ++m)
      f.points.push_back({static_cast<float>(m), static_cast<float>(t), -static_cast<float>(m), m % 7 == 3 ? -1.0f : 0.0f});
  const fs::path path = save(f.build(), "labels3.c3d");
  const dh::MarkerSequence s = dh::read_c3d(path);
  REQUIRE(s.marker_count() == n);
  for (int m = 0; m < n; ++m) {
    CHECK(s.labels[static_cast<std::size_t>(m)] == numbered("M", m));
    CHECK(s.is_observed(1, m) == (m % 7 != 3));
    if (m % 7 != 3) CHECK(s.position(1, m) == Eigen::Vector3f(static_cast<float>(m), 1, -static_cast<float>(m)));
  }
  const dh::C3dInfo info = dh::inspect_c3d(path);
  CHECK(info.find("POINT", "LABELS")->strings.size() == 255);
  CHECK(info.find("POINT", "LABELS2")->strings.size() == 255);
  CHECK(info.find("POINT", "LABELS3")->strings.size() == 90);
}

TEST_CASE("C3D fixture: more than 65535 frames (float POINT:FRAMES, TRIAL fields, LONG_FRAMES)") {
  Fixture f;
  f.float_storage = false;
  f.scale = 0.25f;
  f.labels = {"P"};
  f.frames = 70001;
  for (int t = 0; t < f.frames; ++t) f.points.push_back({static_cast<float>(t % 30000), 1, 2, t % 2 ? -1.0f : 0.0f});
  for (FramesAs as : {FramesAs::Float, FramesAs::Trial65535, FramesAs::LongFrames65535}) {
    f.frames_as = as;
    const fs::path path = save(f.build(), "long.c3d");
    const dh::C3dInfo info = dh::inspect_c3d(path);
    CHECK(info.header_last_frame == 65535);  // the header word saturates
    CHECK(info.frames == 70001);
    const dh::MarkerSequence s = dh::read_c3d(path);
    REQUIRE(s.frame_count() == 70001);
    CHECK(s.position(70000, 0) == Eigen::Vector3f(static_cast<float>(70000 % 30000) * 0.25f, 0.25f, 0.5f));
    CHECK(!s.is_observed(69999, 0));
  }
  // POINT:FRAMES = 65535 with neither TRIAL nor LONG_FRAMES means exactly 65535 frames.
  f.frames_as = FramesAs::Int16;
  f.frames = 65535;
  f.points.resize(65535);
  CHECK(dh::read_c3d(save(f.build(), "exact65535.c3d")).frame_count() == 65535);
}

TEST_CASE("C3D fixture: without POINT:FRAMES the header's frame range gives the count") {
  Fixture f = basic_fixture(kMips, false);
  f.frames_as = FramesAs::Absent;
  check_basic(dh::read_c3d(save(f.build(), "no_frames.c3d")), false);
}

// ---- the writer, checked against the specification -------------------------------------------------------

TEST_CASE("C3D writer float: header words, parameters and data bytes are as specified") {
  const dh::MarkerSequence s = small_sequence();
  const fs::path path = output_dir() / "written_float.c3d";
  dh::write_c3d(path, s);
  const Bytes b = load(path);
  REQUIRE(b.size() % 512 == 0);
  // Header.
  CHECK(b[0] == 2);
  CHECK(b[1] == 0x50);
  CHECK(le16(b, 2) == 3);      // word 2: points
  CHECK(le16(b, 4) == 0);      // word 3: analog values per frame
  CHECK(le16(b, 6) == 1);      // word 4: first frame
  CHECK(le16(b, 8) == 4);      // word 5: last frame
  CHECK(le16(b, 10) == 0);     // word 6: max gap
  float max_abs = 0;
  for (int t = 0; t < 4; ++t)
    for (int m = 0; m < 3; ++m)
      if (s.observed(t, m)) max_abs = std::max(max_abs, s.position(t, m).cwiseAbs().maxCoeff());
  CHECK(lef32(b, 12) == -(max_abs / 32000.0f));  // words 7-8: scale (negative: float)
  CHECK(le16(b, 16) == 3);                       // word 9: DATA_START (parameters fit in block 2)
  CHECK(le16(b, 18) == 0);                       // word 10
  CHECK(lef32(b, 20) == 120.0f);                 // words 11-12: rate
  for (std::size_t i = 24; i < 512; ++i) CHECK(b[i] == 0);
  // Parameter header: Intel.
  CHECK(b[512] == 0x01);
  CHECK(b[513] == 0x50);
  CHECK(b[514] == 1);
  CHECK(b[515] == 84);
  // Records as bytes: POINT group, then POINT:USED locked int16 scalar = 3.
  CHECK(Bytes(b.begin() + 516, b.begin() + 523) == Bytes{0x05, 0xFF, 'P', 'O', 'I', 'N', 'T'});
  auto record = [&](const Bytes& head) {
    const std::size_t at = find_bytes(b, head);
    REQUIRE(at != std::string::npos);
    return at + head.size() + 2;  // past the next-record offset
  };
  std::size_t p = record({0xFC, 0x01, 'U', 'S', 'E', 'D'});
  CHECK(Bytes(b.begin() + static_cast<long>(p), b.begin() + static_cast<long>(p) + 4) == Bytes{0x02, 0x00, 0x03, 0x00});
  p = record({0xFB, 0x01, 'S', 'C', 'A', 'L', 'E'});
  CHECK(b[p] == 4);
  CHECK(b[p + 1] == 0);
  CHECK(lef32(b, p + 2) == lef32(b, 12));
  p = record({0xFC, 0x01, 'R', 'A', 'T', 'E'});
  CHECK(lef32(b, p + 2) == 120.0f);
  p = record({0xF6, 0x01, 'D', 'A', 'T', 'A', '_', 'S', 'T', 'A', 'R', 'T'});
  CHECK(le16(b, p + 2) == 3);
  p = record({0xFA, 0x01, 'F', 'R', 'A', 'M', 'E', 'S'});
  CHECK(b[p] == 2);
  CHECK(le16(b, p + 2) == 4);
  p = record({0x05, 0x01, 'U', 'N', 'I', 'T', 'S'});
  CHECK(Bytes(b.begin() + static_cast<long>(p), b.begin() + static_cast<long>(p) + 5) == Bytes{0xFF, 1, 2, 'm', 'm'});
  p = record({0x06, 0x01, 'L', 'A', 'B', 'E', 'L', 'S'});
  CHECK(b[p] == 0xFF);
  CHECK(b[p + 1] == 2);
  CHECK(b[p + 2] == 8);
  CHECK(b[p + 3] == 3);
  CHECK(std::string(b.begin() + static_cast<long>(p) + 4, b.begin() + static_cast<long>(p) + 28) ==
        "A       LONGNAMEC       ");
  CHECK(find_bytes(b, {0x06, 0xFE, 'A', 'N', 'A', 'L', 'O', 'G'}) != std::string::npos);
  p = record({0xFC, 0x02, 'U', 'S', 'E', 'D'});
  CHECK(le16(b, p + 2) == 0);
  // Data from block 3: x, y, z, residual floats.
  const std::size_t data = 2 * 512;
  for (int t = 0; t < 4; ++t)
    for (int m = 0; m < 3; ++m) {
      const std::size_t at = data + static_cast<std::size_t>(t * 3 + m) * 16;
      if (s.observed(t, m)) {
        for (int c = 0; c < 3; ++c) CHECK(lef32(b, at + 4 * static_cast<std::size_t>(c)) == s.positions(t, 3 * m + c));
        CHECK(lef32(b, at + 12) == 0.0f);
      } else {
        for (int c = 0; c < 3; ++c) CHECK(lef32(b, at + 4 * static_cast<std::size_t>(c)) == 0.0f);
        CHECK(Bytes(b.begin() + static_cast<long>(at) + 12, b.begin() + static_cast<long>(at) + 16) ==
              Bytes{0x00, 0x00, 0x80, 0xBF});  // -1.0f
      }
    }
  // The last record's next-offset is 0: inspect walks exactly the records written.
  const dh::C3dInfo info = dh::inspect_c3d(path);
  CHECK(info.parameters.size() == 9);
  // And it reads back exactly.
  const dh::MarkerSequence r = dh::read_c3d(path);
  CHECK(r.labels == s.labels);
  CHECK(r.rate_hz == 120.0);
  CHECK(r.observed == s.observed);
  CHECK(r.positions == s.positions);
}

TEST_CASE("C3D writer int16: scale, integer coordinates and residual -1 as specified") {
  const dh::MarkerSequence s = small_sequence();
  const fs::path path = output_dir() / "written_int.c3d";
  dh::write_c3d(path, s, {dh::C3dStorage::ScaledInt16, 0.25f});
  const Bytes b = load(path);
  CHECK(lef32(b, 12) == 0.25f);
  const dh::C3dInfo info = dh::inspect_c3d(path);
  CHECK(!info.float_storage);
  CHECK(info.find("POINT", "SCALE")->numbers.at(0) == 0.25);
  const std::size_t data = (info.data_start - 1) * 512u;
  CHECK(data == 1024);
  for (int t = 0; t < 4; ++t)
    for (int m = 0; m < 3; ++m) {
      const std::size_t at = data + static_cast<std::size_t>(t * 3 + m) * 8;
      for (int c = 0; c < 3; ++c) {
        const auto v = static_cast<std::int16_t>(le16(b, at + 2 * static_cast<std::size_t>(c)));
        CHECK(v == (s.observed(t, m) ? std::lround(s.positions(t, 3 * m + c) / 0.25f) : 0));
      }
      CHECK(static_cast<std::int16_t>(le16(b, at + 6)) == (s.observed(t, m) ? 0 : -1));
    }
  // The values are multiples of 0.25 mm, so the round trip is exact.
  const dh::MarkerSequence r = dh::read_c3d(path);
  CHECK(r.observed == s.observed);
  CHECK(r.positions == s.positions);
}

TEST_CASE("C3D writer: LABELS2 past 255 markers, FRAMES past 65535 as the spec recommends") {
  const int n = 300;
  std::vector<std::string> labels;
  for (int m = 0; m < n; ++m) labels.push_back(numbered("MK", m));
  dh::MarkerSequence wide = dh::MarkerSequence::with_size(2, labels, 60.0);
  wide.observed.setOnes();
  for (int m = 0; m < n; ++m) wide.positions(1, 3 * m) = static_cast<float>(m);
  const fs::path wide_path = output_dir() / "written_wide.c3d";
  dh::write_c3d(wide_path, wide);
  const dh::C3dInfo wide_info = dh::inspect_c3d(wide_path);
  CHECK(wide_info.header_points == 300);
  REQUIRE(wide_info.find("POINT", "LABELS2") != nullptr);
  CHECK(wide_info.find("POINT", "LABELS")->dimensions == std::vector<int>{5, 255});
  CHECK(wide_info.find("POINT", "LABELS2")->dimensions == std::vector<int>{5, 45});
  CHECK(wide_info.find("POINT", "LABELS2")->strings.front() == "MK255");
  const dh::MarkerSequence wide_back = dh::read_c3d(wide_path);
  CHECK(wide_back.labels == labels);
  CHECK(wide_back.positions == wide.positions);

  dh::MarkerSequence longs = dh::MarkerSequence::with_size(70000, {"X"}, 1000.0);
  for (int t = 0; t < 70000; t += 3) {
    longs.observed(t, 0) = 1;
    longs.positions(t, 1) = static_cast<float>(t);
  }
  const fs::path long_path = output_dir() / "written_long.c3d";
  dh::write_c3d(long_path, longs);
  const Bytes b = load(long_path);
  CHECK(le16(b, 6) == 1);
  CHECK(le16(b, 8) == 65535);  // header word 5 saturates
  const dh::C3dInfo info = dh::inspect_c3d(long_path);
  const dh::C3dParameter* frames = info.find("POINT", "FRAMES");
  REQUIRE(frames != nullptr);
  CHECK(frames->type == 4);
  CHECK(frames->numbers.at(0) == 70000.0);
  CHECK(info.find("POINT", "LONG_FRAMES")->numbers.at(0) == 70000.0);
  CHECK(info.find("TRIAL", "ACTUAL_START_FIELD")->numbers == std::vector<double>{1, 0});
  CHECK(info.find("TRIAL", "ACTUAL_END_FIELD")->numbers == std::vector<double>{70000 - 65536, 1});
  const dh::MarkerSequence back = dh::read_c3d(long_path);
  CHECK(back.frame_count() == 70000);
  CHECK(back.observed == longs.observed);
  CHECK(back.positions == longs.positions);
}

TEST_CASE("C3D writer: refuses what C3D cannot hold and leaves no file behind") {
  dh::MarkerSequence s = small_sequence();
  const fs::path path = output_dir() / "refused.c3d";
  fs::remove(path);
  s.positions(0, 0) = 20000.0f;  // 20000 / 0.01 does not fit in int16
  CHECK_THROWS_AS(dh::write_c3d(path, s, {dh::C3dStorage::ScaledInt16, 0.01f}), dh::Error);
  s.positions(0, 0) = std::numeric_limits<float>::infinity();
  CHECK_THROWS_AS(dh::write_c3d(path, s), dh::Error);
  CHECK(!fs::exists(path));
  CHECK_THROWS_AS(dh::write_c3d(output_dir() / "no_such_folder" / "x.c3d", small_sequence()), dh::Error);
  // A missing marker may hold anything: it is written as 0, 0, 0.
  s.observed(0, 0) = 0;
  dh::write_c3d(path, s);
  CHECK(dh::read_c3d(path).position(0, 0) == Eigen::Vector3f::Zero());
}

// ---- bad input ------------------------------------------------------------------------------------------

TEST_CASE("C3D bad input: truncated header") {
  Bytes b = basic_fixture(kIntel, true).build();
  b.resize(300);
  check_error(save(b, "bad_short.c3d"), {"truncated", "512"});
  check_error(save({}, "bad_empty.c3d"), {"truncated"});
}

TEST_CASE("C3D bad input: truncated data section (frames × points larger than the file)") {
  Bytes b = basic_fixture(kIntel, true).build();
  b.resize(b.size() - 10);
  check_error(save(b, "bad_truncated_data.c3d"), {"byte 1024", "3 frames", "3 points", "need 144 bytes"});
}

TEST_CASE("C3D bad input: wrong key byte (header byte 2 must be 0x50)") {
  Bytes b = basic_fixture(kIntel, true).build();
  b[1] = 0x51;
  check_error(save(b, "bad_key.c3d"), {"byte 1", "0x50"});
}

TEST_CASE("C3D bad input: processor type byte not 84, 85 or 86") {
  for (std::uint8_t processor : {std::uint8_t{83}, std::uint8_t{87}, std::uint8_t{0}}) {
    Bytes b = basic_fixture(kIntel, true).build();
    b[512 + 3] = processor;
    check_error(save(b, "bad_processor.c3d"), {"byte 515", "processor type", "84 (Intel)"});
  }
}

TEST_CASE("C3D bad input: parameter block pointer beyond the file or into the header") {
  Bytes b = basic_fixture(kIntel, true).build();
  b[0] = 200;
  check_error(save(b, "bad_param_block.c3d"), {"byte 101888", "parameter section"});
  b[0] = 1;
  check_error(save(b, "bad_param_block1.c3d"), {"byte 0", ">= 2"});
}

TEST_CASE("C3D bad input: parameter records running off the end of the section") {
  const Fixture f = basic_fixture(kIntel, true);
  {
    // A next-record offset pointing far past the section.
    Bytes b = f.build();
    const std::size_t used = find_bytes(b, {0xFC, 0x01, 'U', 'S', 'E', 'D'});
    b[used + 6] = 0xF0;
    b[used + 7] = 0x7F;
    check_error(save(b, "bad_offset.c3d"), {byte_at(used + 6), "past the end of the parameter section"});
  }
  {
    // A record whose data would run past the section: LABELS claims 255 × 255 characters.
    Bytes b = f.build();
    const std::size_t labels = find_bytes(b, {0x06, 0x01, 'L', 'A', 'B', 'E', 'L', 'S'});
    b[labels + 12] = 255;
    b[labels + 13] = 255;
    check_error(save(b, "bad_labels_size.c3d"), {byte_at(labels), "runs past the end", "data"});
  }
  {
    // The records never end: every byte of the section is a chain of records with no terminator.
    Bytes b = f.build();
    const std::size_t last_group = find_bytes(b, {0x06, 0xFE, 'A', 'N', 'A', 'L', 'O', 'G'});
    REQUIRE(last_group != std::string::npos);
    // Make the last record's (ANALOG:RATE) offset non-zero so parsing continues into the zero padding, which
    // ends the section (a zero name length), then into nothing: offset pointing exactly to section end + 2.
    Bytes c = b;
    c[514] = 1;
    const std::size_t rate = find_bytes(c, {0xFC, 0x02, 'R', 'A', 'T', 'E'});
    const std::size_t field = rate + 6;
    const std::size_t to_end = 1024 - field;  // the next record would start at the section's end
    c[field] = static_cast<std::uint8_t>(to_end & 0xFF);
    c[field + 1] = static_cast<std::uint8_t>(to_end >> 8);
    check_error(save(c, "bad_no_end.c3d"), {"runs past the end of the parameter section"});
  }
  {
    // The parameter section declares more blocks than the file has.
    Bytes b = f.build();
    b[514] = 100;
    check_error(save(b, "bad_param_blocks.c3d"), {"byte 514", "declares 100 blocks"});
  }
  {
    // A parameter type that does not exist.
    Bytes b = f.build();
    const std::size_t used = find_bytes(b, {0xFC, 0x01, 'U', 'S', 'E', 'D'});
    b[used + 8] = 3;
    check_error(save(b, "bad_type.c3d"), {byte_at(used + 8), "has type 3"});
  }
}

TEST_CASE("C3D bad input: DATA_START beyond the file") {
  Fixture f = basic_fixture(kIntel, true);
  Bytes b = f.build();
  const Encoder e{kIntel};
  e.set_u16(b, 16, 40);
  const std::size_t start = find_bytes(b, {0xF6, 0x01, 'D', 'A', 'T', 'A', '_', 'S', 'T', 'A', 'R', 'T'});
  e.set_u16(b, start + 12 + 2 + 2, 40);
  check_error(save(b, "bad_data_start.c3d"), {"byte 16", "DATA_START block 40", "beyond the end of the file"});
  // Header word 9 and POINT:DATA_START disagree.
  Bytes c = f.build();
  e.set_u16(c, 16, 4);
  check_error(save(c, "bad_data_start_disagree.c3d"), {"POINT:DATA_START is 3", "header word 9 says 4"});
  // DATA_START pointing into the parameter section.
  Bytes d = f.build();
  e.set_u16(d, 16, 2);
  e.set_u16(d, start + 12 + 2 + 2, 2);
  check_error(save(d, "bad_data_start_params.c3d"), {"byte 16", "after the parameter section"});
}

TEST_CASE("C3D bad input: frames × points larger than the file is refused before allocating") {
  Fixture f = basic_fixture(kIntel, true);
  f.frames_as = FramesAs::Float;
  f.declared_frames = 2000000000;  // 2e9 frames × 3 points × 16 bytes
  Bytes b = f.build();
  check_error(save(b, "bad_huge_frames.c3d"), {"2000000000 frames", "bytes of data"});
  // 65535 points as well: 65535 × 4 values × 4 bytes per frame.
  f.declared_frames = 1000000;
  f.header_points = 65535;
  b = f.build();
  const std::size_t used = find_bytes(b, {0xFC, 0x01, 'U', 'S', 'E', 'D'});
  Encoder{kIntel}.set_u16(b, used + 10, 65535);
  check_error(save(b, "bad_huge_points.c3d"), {"1000000 frames", "65535 points"});
}

TEST_CASE("C3D bad input: counts that disagree") {
  Fixture f = basic_fixture(kDec, false);
  f.header_points = 4;  // header word 2 vs POINT:USED 3
  check_error(save(f.build(), "bad_points_disagree.c3d"), {"POINT:USED is 3", "header word 2 says 4"});
  Fixture g = basic_fixture(kMips, true);
  g.labels_written = 2;  // 2 labels for 3 points
  check_error(save(g.build(), "bad_labels_count.c3d"), {"2 labels", "3 points"});
}

TEST_CASE("C3D bad input: NaN or Inf coordinates of a valid marker, a NaN residual") {
  for (int processor : {kIntel, kMips}) {
    Fixture f = basic_fixture(processor, true);
    f.points[1][1] = kNaN;  // frame 1, LIP2, residual 773: valid
    check_error(save(f.build(), "bad_nan.c3d"), {byte_at(1024 + 16), "point 2 (LIP2) in frame 1", "NaN"});
    f = basic_fixture(processor, true);
    f.points[5][2] = std::numeric_limits<float>::infinity();
    check_error(save(f.build(), "bad_inf.c3d"), {"frame 2", "infinite"});
    f = basic_fixture(processor, true);
    f.points[0][3] = kNaN;
    check_error(save(f.build(), "bad_nan_residual.c3d"), {byte_at(1024 + 12), "residual"});
  }
  // A DEC "reserved operand" (sign set, exponent 0) is not a number either.
  Fixture d = basic_fixture(kDec, true);
  Bytes b = d.build();
  b[1024 + 0] = 0x00;
  b[1024 + 1] = 0x80;
  check_error(save(b, "bad_dec_reserved.c3d"), {"point 1 (LIP1) in frame 1"});
}

TEST_CASE("C3D bad input: zero scale, bad rate, unknown units, header/parameter storage disagreement") {
  Fixture f = basic_fixture(kIntel, true);
  f.scale = 0;
  check_error(save(f.build(), "bad_scale.c3d"), {"POINT:SCALE", "non-zero"});
  f = basic_fixture(kIntel, true);
  f.rate = -5;
  check_error(save(f.build(), "bad_rate.c3d"), {"POINT:RATE", "> 0"});
  f = basic_fixture(kIntel, true);
  f.units = "ft";
  check_error(save(f.build(), "bad_units.c3d"), {"POINT:UNITS is \"ft\"", "\"mm\""});
  f = basic_fixture(kIntel, true);
  Bytes b = f.build();
  Encoder{kIntel}.set_f32(b, 12, 0.1f);  // header says int16, POINT:SCALE says float
  check_error(save(b, "bad_scale_sign.c3d"), {"byte 12", "disagree"});
}

TEST_CASE("C3D: read_markers picks the reader by extension") {
  const fs::path path = save(basic_fixture(kIntel, false).build(), "BY_EXTENSION.C3D");
  check_basic(dh::read_markers(path), false);
  CHECK_THROWS_AS(dh::read_markers(output_dir() / "x.xyz"), dh::Error);
  CHECK_THROWS_AS(dh::read_c3d(output_dir() / "does_not_exist.c3d"), dh::Error);
}
