// TRC marker files in the OpenSim layout (see marker_io.h for the exact lines), read and written.
// Reading makes one pass to find the lines and check every row's field count before allocating, so a
// header cannot make us allocate more than the file holds.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/marker_io.h"
#include "formats/text_fields.h"

namespace dh {

namespace {

using text::iequals;
using text::Line;
using text::split_lines;
using text::trim;

std::string at_line(std::size_t line) { return "line " + std::to_string(line); }

enum class Field { Number, Missing, Infinite, Bad };

// Empty or NaN = missing. from_chars parses "nan"/"inf" in any case; a leading '+' is allowed here.
Field parse_field(std::string_view s, float& value) {
  s = trim(s);
  if (s.empty()) return Field::Missing;
  if (!text::parse_number(s, value)) return Field::Bad;
  if (std::isnan(value)) return Field::Missing;
  if (std::isinf(value)) return Field::Infinite;
  return Field::Number;
}

// A number field of the header or of the Frame#/Time columns, blanks around it allowed.
bool parse_number(std::string_view s, double& value) { return text::parse_number(trim(s), value); }

void append_float(std::string& out, float v) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  out.append(buffer, result.ptr);
}
void append_double(std::string& out, double v) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  out.append(buffer, result.ptr);
}

}  // namespace

namespace {

// Lines 2 and 3 of the header: the names, and under them the values, of DataRate, NumFrames, NumMarkers,
// Units.
struct TrcHeader {
  double rate = 0, frames = 0, markers = 0;
  float factor = 1;  // Units to mm
};

TrcHeader read_trc_header(const std::vector<Line>& lines, const std::string& file) {
  TrcHeader h;
  const std::vector<std::string_view> keys = text::split_fields(lines[1].text, '\t');
  const std::vector<std::string_view> values = text::split_fields(lines[2].text, '\t');
  auto value_of = [&](std::string_view key) -> std::string_view {
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (iequals(trim(keys[i]), key)) {
        if (i >= values.size())
          throw file_error(file, at_line(3), "no value under \"" + std::string(key) + "\" (line 2)");
        return trim(values[i]);
      }
    throw file_error(file, at_line(2), "expected a \"" + std::string(key) + "\" column in the TRC header");
  };
  if (!parse_number(value_of("DataRate"), h.rate) || !std::isfinite(h.rate) || h.rate <= 0)
    throw file_error(file, at_line(3),
                     "DataRate is \"" + std::string(value_of("DataRate")) + "\", expected a rate > 0 Hz");
  auto whole = [&](std::string_view key, double& v) {
    if (!parse_number(value_of(key), v) || !(v >= 0) || v != std::floor(v) || v > 2147483647.0)
      throw file_error(file, at_line(3),
                       std::string(key) + " is \"" + std::string(value_of(key)) + "\", expected a whole number >= 0");
  };
  whole("NumFrames", h.frames);
  whole("NumMarkers", h.markers);
  const std::string_view units = value_of("Units");
  if (iequals(units, "mm"))
    h.factor = 1.0f;
  else if (iequals(units, "cm"))
    h.factor = 10.0f;
  else if (iequals(units, "m"))
    h.factor = 1000.0f;
  else
    throw file_error(file, at_line(3), "Units is \"" + std::string(units) + "\", expected mm, cm or m");

  return h;
}

// Line 4: Frame#, Time, then each label followed by two empty fields.
std::vector<std::string> read_trc_labels(const Line& line, const std::string& file) {
  std::vector<std::string> labels;
  const std::vector<std::string_view> names = text::split_fields(line.text, '\t');
  if (names.size() < 2 || !iequals(trim(names[0]), "Frame#") || !iequals(trim(names[1]), "Time"))
    throw file_error(file, at_line(4), "expected \"Frame#<tab>Time<tab><marker names>…\"");
  for (std::size_t i = 2; i < names.size(); ++i) {
    const std::string_view name = trim(names[i]);
    if (name.empty()) continue;
    if ((i - 2) % 3 != 0)
      throw file_error(file, at_line(4),
                       "marker name \"" + std::string(name) + "\" in field " + std::to_string(i + 1) +
                           ", expected names in fields 3, 6, 9, … (each followed by two empty fields)");
    labels.emplace_back(name);
  }
  return labels;
}

// One data row into frame t: Frame#, Time, then x y z per marker (empty or nan = missing), in `factor` units.
void read_trc_row(const Line& line, std::size_t t, std::size_t fields_expected, float factor,
                  const std::string& file, MarkerSequence& out) {
  const std::size_t n = out.labels.size();
  text::FieldCursor cursor(line.text, '\t');
  for (const char* what : {"Frame#", "Time"}) {
    double v;
    const std::string_view field = cursor.next();
    if (!parse_number(field, v) || !std::isfinite(v))
      throw file_error(file, at_line(line.number),
                       std::string(what) + " field is \"" + std::string(field) + "\", expected a number");
  }
  float* row = out.positions.row(static_cast<Eigen::Index>(t)).data();
  for (std::size_t m = 0; m < n; ++m) {
    float xyz[3];
    bool missing = false;
    for (int c = 0; c < 3; ++c) {
      const std::string_view field = cursor.next();
      switch (parse_field(field, xyz[c])) {
        case Field::Number:
          break;
        case Field::Missing:
          missing = true;
          break;
        case Field::Infinite:
          throw file_error(file, at_line(line.number),
                           "field " + std::to_string(cursor.column()) + " (" + out.labels[m] + " " +
                               "XYZ"[c] + ") is infinite, expected a number, empty or nan");
        case Field::Bad:
          throw file_error(file, at_line(line.number),
                           "field " + std::to_string(cursor.column()) + " (" + out.labels[m] + " " +
                               "XYZ"[c] + ") is \"" + std::string(field) +
                               "\", expected a number, empty or nan");
      }
    }
    if (missing) continue;
    for (int c = 0; c < 3; ++c) row[3 * m + c] = xyz[c] * factor;
    out.observed(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(m)) = 1;
  }
  // Whatever follows must be empty (trailing tabs).
  while (!cursor.done()) {
    const std::string_view field = cursor.next();
    if (!trim(field).empty())
      throw file_error(file, at_line(line.number),
                       "field " + std::to_string(cursor.column()) + " is \"" + std::string(field) +
                           "\", expected " + std::to_string(fields_expected) + " fields per row");
  }
}

}  // namespace

MarkerSequence read_trc(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string data = read_file_bytes(path);
  const std::vector<Line> lines = split_lines(data);
  if (lines.size() < 5)
    throw file_error(file, at_line(lines.size() + 1),
                     "truncated: a TRC file has 5 header lines (PathFileType, the two DataRate lines, the "
                     "marker names, X1 Y1 Z1…), the file has " +
                         std::to_string(lines.size()));
  if (trim(lines[0].text).substr(0, 12) != "PathFileType")
    throw file_error(file, at_line(1), "expected a TRC header starting with \"PathFileType\"");

  const TrcHeader header = read_trc_header(lines, file);
  std::vector<std::string> labels = read_trc_labels(lines[3], file);
  const std::size_t n = labels.size();
  if (n != static_cast<std::size_t>(header.markers))
    throw file_error(file, at_line(4),
                     "names " + std::to_string(n) + " markers, NumMarkers (line 3) says " +
                         std::to_string(static_cast<long long>(header.markers)));

  // Data rows (line 6 on; blank lines skipped). Check every row's width before allocating.
  const std::size_t fields_expected = 2 + 3 * n;
  std::vector<const Line*> rows;
  for (std::size_t i = 5; i < lines.size(); ++i) {
    if (trim(lines[i].text).empty()) continue;
    const std::size_t fields = 1 + static_cast<std::size_t>(std::count(lines[i].text.begin(), lines[i].text.end(), '\t'));
    if (fields < fields_expected)
      throw file_error(file, at_line(lines[i].number),
                       "row has " + std::to_string(fields) + " fields, expected " + std::to_string(fields_expected) +
                           " (Frame#, Time, x y z for each of " + std::to_string(n) + " markers)");
    rows.push_back(&lines[i]);
  }
  if (rows.size() != static_cast<std::size_t>(header.frames))
    throw file_error(file, at_line(3),
                     "NumFrames says " + std::to_string(static_cast<long long>(header.frames)) +
                         " frames, the file has " + std::to_string(rows.size()) + " data rows");

  MarkerSequence out =
      MarkerSequence::with_size(static_cast<int>(rows.size()), std::move(labels), header.rate);
  for (std::size_t t = 0; t < rows.size(); ++t)
    read_trc_row(*rows[t], t, fields_expected, header.factor, file, out);
  return out;
}

void write_trc(const std::filesystem::path& path, const MarkerSequence& markers) {
  const std::string file = path.string();
  const int n = markers.marker_count();
  const int frames = markers.frame_count();
  if (markers.positions.cols() != 3 * n || markers.observed.cols() != n || markers.observed.rows() != frames)
    throw Error(file + ": cannot write TRC: the marker sequence's sizes disagree");
  if (!std::isfinite(markers.rate_hz) || markers.rate_hz <= 0)
    throw Error(file + ": cannot write TRC: rate " + std::to_string(markers.rate_hz) + " Hz, expected > 0");
  for (const std::string& label : markers.labels)
    if (label.empty() || label.find_first_of("\t\r\n") != std::string::npos || trim(label) != label)
      throw Error(file + ": cannot write TRC: label \"" + label +
                  "\" is empty, has surrounding blanks or contains a tab or line break");

  std::string out;
  out.reserve(256 + static_cast<std::size_t>(n) * 40 +
              static_cast<std::size_t>(frames) * (32 + static_cast<std::size_t>(n) * 3 * 14));
  out += "PathFileType\t4\t(X/Y/Z)\t" + path.filename().string() + "\n";
  out += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  append_double(out, markers.rate_hz);
  out += '\t';
  append_double(out, markers.rate_hz);
  out += "\t" + std::to_string(frames) + "\t" + std::to_string(n) + "\tmm\t";
  append_double(out, markers.rate_hz);
  out += "\t1\t" + std::to_string(frames) + "\n";
  out += "Frame#\tTime";
  for (const std::string& label : markers.labels) out += "\t" + label + "\t\t";
  out += "\n\t";
  for (int m = 1; m <= n; ++m) {
    const std::string k = std::to_string(m);
    out += "\tX" + k + "\tY" + k + "\tZ" + k;
  }
  out += "\n\n";
  for (int t = 0; t < frames; ++t) {
    out += std::to_string(t + 1);
    out += '\t';
    append_double(out, t / markers.rate_hz);
    const float* row = markers.positions.row(t).data();
    for (int m = 0; m < n; ++m) {
      if (!markers.observed(t, m)) {
        out += "\t\t\t";
        continue;
      }
      for (int c = 0; c < 3; ++c) {
        const float v = row[3 * m + c];
        if (!std::isfinite(v))
          throw Error(file + ": cannot write TRC: marker " + markers.labels[static_cast<std::size_t>(m)] +
                      " in frame " + std::to_string(t + 1) + " is observed but not finite");
        out += '\t';
        append_float(out, v);
      }
    }
    out += '\n';
  }
  write_file_atomic(path, std::string_view(out));
}

}  // namespace dh
