// Marker-sequence files: C3D (read/write), TRC (read/write), CSV (read). All produce one MarkerSequence
// in mm. Every reader throws dh::Error naming the file, the place (byte offset or line) and what was
// expected; no reader crashes or allocates more than the file could hold.
//
// Index: C3D (read_c3d, write_c3d, inspect_c3d) · TRC (read_trc, write_trc) · CSV (read_marker_csv) ·
// read_markers (by extension).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "common/marker_sequence.h"

namespace dh {

// ---------------------------------------------------------------------------------------------------------
// C3D ("The C3D File Format User Guide", c3d.org).
//
// Reading accepts the three processor types (Intel, DEC, SGI/MIPS; parameter header byte 4), float storage
// (POINT:SCALE < 0) and scaled int16 storage (POINT:SCALE > 0), analog samples interleaved with the points
// (skipped), POINT:LABELS + LABELS2, LABELS3, … (more than 255 markers), POINT:UNITS "mm"/"cm"/"m"
// (converted to mm) and frame counts beyond 65535 (POINT:FRAMES as int16 read unsigned, or float; when it
// is 65535, POINT:LONG_FRAMES or TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD give the real count). A marker is
// missing in a frame when its residual word is negative (only the sign is trusted); its x, y, z are ignored.
//
// Writing: see write_c3d below for the exact header words and parameters produced.
enum class C3dStorage { Float, ScaledInt16 };

struct C3dWriteOptions {
  C3dStorage storage = C3dStorage::Float;
  float int16_scale = 0.01f;  // mm per integer step when storage = ScaledInt16
};

MarkerSequence read_c3d(const std::filesystem::path& path);

// Writes an Intel (processor byte 84) C3D file, atomically. Layout, exactly:
//   Block 1, header (16-bit little-endian words, numbered from 1 as in the User Guide):
//     byte 1 = 2 (parameter section starts at block 2), byte 2 = 0x50;
//     word 2 = N markers; word 3 = 0 (no analog); word 4 = 1 (first frame); word 5 = min(T, 65535);
//     word 6 = 0 (max interpolation gap); words 7-8 = POINT:SCALE (float); word 9 = DATA_START;
//     word 10 = 0 (analog samples per frame); words 11-12 = rate_hz (float); every other word 0.
//   Block 2…: parameter header bytes {0x01, 0x50, parameter block count P, 84}, then records in this order
//     (group ids POINT = 1, ANALOG = 2, FORCE_PLATFORM = 3, TRIAL = 4; "locked" = negative name length):
//     POINT group; POINT:USED int16 = N (locked); POINT:SCALE float (locked); POINT:RATE float = rate_hz
//     (locked); POINT:DATA_START int16 = 2 + P (locked); POINT:FRAMES (locked) = T as int16 when T < 65535,
//     else as float; only when T >= 65535: POINT:LONG_FRAMES float = T (locked);
//     POINT:UNITS char[2] = "mm"; POINT:LABELS char[W, min(N, 255)], then POINT:LABELS2, LABELS3, … with
//     the next 255 labels each (W = longest label, at least 1; shorter labels padded with spaces);
//     ANALOG group; ANALOG:USED int16 = 0; FORCE_PLATFORM group; FORCE_PLATFORM:USED int16 = 0;
//     only when T >= 65535: TRIAL group; TRIAL:ACTUAL_START_FIELD int16[2] = {1, 0};
//     TRIAL:ACTUAL_END_FIELD int16[2] = {T & 0xFFFF, T >> 16}. The last record's next-offset is 0.
//   Data from block DATA_START: per frame, per marker x, y, z, residual.
//     Float: POINT:SCALE = -(max |observed coordinate|, mm) / 32000 computed in float, or -0.01 when no
//     coordinate is observed or all are 0; coordinates as floats (mm); residual 0.0 (seen) or -1.0
//     (missing, with x = y = z = 0).
//     ScaledInt16: POINT:SCALE = options.int16_scale; coordinates round(mm / scale) as int16; residual 0
//     (seen) or -1 (missing, x = y = z = 0). Throws dh::Error when a coordinate does not fit in int16.
//   The file is padded with zeros to a multiple of 512 bytes.
// Throws dh::Error for what C3D cannot hold: more than 65535 markers, labels longer than 255 bytes,
// a parameter section over 255 blocks, non-finite observed coordinates, a rate that is not > 0.
void write_c3d(const std::filesystem::path& path, const MarkerSequence& markers,
               const C3dWriteOptions& options = {});

enum class C3dProcessor : int { Intel = 84, Dec = 85, Mips = 86 };

// One parameter record as stored. Numeric values are decoded for the file's processor type; int16 values
// are kept signed as stored (C3D counts such as USED or FRAMES are read unsigned by the reader).
struct C3dParameter {
  std::string group;  // group name ("POINT"), empty if the group record is missing
  std::string name;   // parameter name ("USED")
  int group_id = 0;   // positive id linking it to its group
  bool locked = false;
  int type = 0;                 // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dimensions;  // empty = scalar
  std::vector<double> numbers;  // type 1, 2, 4: every element in file (FORTRAN) order
  // type -1: with 0 or 1 dimensions one string; with 2 or more, dimensions[0] is the string length and the
  // rest count the strings. Trailing spaces and NULs are removed.
  std::vector<std::string> strings;
  std::string description;
  std::size_t offset = 0;  // byte offset of the record in the file
};

// What a C3D file declares, decoded but not interpreted further: for tests that check a file's header and
// parameters byte for byte against the specification, and for diagnostics.
struct C3dInfo {
  // Header section (block 1). header_words[i] is word i + 1 decoded in the file's byte order.
  int parameter_block = 0;  // header byte 1
  int key = 0;              // header byte 2 (0x50)
  std::array<std::uint16_t, 256> header_words{};
  int header_points = 0;                    // word 2
  int header_analog_values_per_frame = 0;   // word 3 (channels × samples per frame)
  int header_first_frame = 0;               // word 4
  int header_last_frame = 0;                // word 5
  int header_max_gap = 0;                   // word 6
  float header_scale = 0;                   // words 7-8
  int header_data_start = 0;                // word 9
  int header_analog_samples_per_frame = 0;  // word 10
  float header_rate = 0;                    // words 11-12

  // Parameter section.
  int parameter_header_byte1 = 0, parameter_header_byte2 = 0;
  int parameter_blocks = 0;  // parameter header byte 3
  C3dProcessor processor = C3dProcessor::Intel;
  std::vector<C3dParameter> parameters;  // in file order

  // The data layout read_c3d uses, resolved from parameters (falling back to header words).
  std::int64_t frames = 0;
  int points = 0;
  int analog_values_per_frame = 0;  // values after the points in each frame
  bool float_storage = true;
  float scale = 0;  // POINT:SCALE
  double rate_hz = 0;
  int data_start = 0;  // block number
  std::size_t data_offset = 0;
  std::size_t file_size = 0;
  std::string units;  // POINT:UNITS as stored ("" when absent)

  // nullptr when absent. Names compare case-insensitively.
  const C3dParameter* find(std::string_view group, std::string_view name) const;
};

// The header, parameters and data layout of a C3D file, as read_c3d resolves them (same checks, same
// errors), without reading the data. Only the tests call it today; it ships because it is the reader's own
// first half (read_c3d is this plus the data section): outside formats/ it would need parse_c3d and
// resolve_layout exposed, more of the reader's inside in the product than this one call.
C3dInfo inspect_c3d(const std::filesystem::path& path);

// ---------------------------------------------------------------------------------------------------------
// TRC (OpenSim layout), tab separated:
//   PathFileType	4	(X/Y/Z)	<file name>
//   DataRate	CameraRate	NumFrames	NumMarkers	Units	OrigDataRate	OrigDataStartFrame	OrigNumFrames
//   120	120	T	N	mm	120	1	T
//   Frame#	Time	L1			L2			…
//   		X1	Y1	Z1	X2	Y2	Z2	…
//   <blank line>
//   1	0	x	y	z	…
// Reading: Units "mm", "cm", "m" (converted to mm); an empty or `nan` field (any of x, y, z) = missing;
// NumFrames and NumMarkers must agree with the data; the blank line is optional; every data row has
// exactly 2 + 3N fields (extra trailing empty fields, i.e. trailing tabs, are tolerated); Inf is an error.
MarkerSequence read_trc(const std::filesystem::path& path);
// Writes the layout above (Units mm, coordinates in shortest round-trip form, missing = empty fields,
// Time = (frame - 1) / rate). Atomic. Labels must not contain tabs or line breaks.
void write_trc(const std::filesystem::path& path, const MarkerSequence& markers);

// ---------------------------------------------------------------------------------------------------------
// Marker CSV, one header line then one line per frame, comma separated:
//   frame,time,<label>_x,<label>_y,<label>_z,<label2>_x,…
//   1,0.0,12.5,-3.25,80.0,,,,…
// - Coordinates in mm. An empty field or NaN (`nan`, `NaN`) in any of a marker's x, y, z = that marker is
//   missing in that frame; Inf is an error.
// - Header names are matched case-insensitively; each marker has three columns `<label>_x`, `_y`, `_z` in
//   that order; fields may be wrapped in double quotes; lines may end in CRLF; blank lines are skipped.
// - `frame` is any number (not checked); `time` is in seconds, strictly increasing, uniformly spaced
//   (each step within 50 % of the median step, so a dropped frame is an error). The rate is
//   (T - 1) / (t_last - t_first), rounded to the nearest integer Hz when within 0.1 % of it; with one
//   frame the rate is 120 Hz.
// - Every row has exactly as many fields as the header.
MarkerSequence read_marker_csv(const std::filesystem::path& path);

// Chooses the reader by extension (.c3d, .trc, .csv, any case); throws dh::Error for any other.
MarkerSequence read_markers(const std::filesystem::path& path);

}  // namespace dh
