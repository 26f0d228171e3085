// Marker CSV (`frame,time,<label>_x,<label>_y,<label>_z,…`), read. The format is documented in
// marker_io.h. Like the TRC reader, one pass checks every row's field count before anything is allocated.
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

using text::iends_with;
using text::iequals;
using text::parse_number;

std::string at(std::size_t line, std::size_t column) {
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// Blanks and one pair of surrounding double quotes removed.
std::string_view clean(std::string_view s) {
  s = text::trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = text::trim(s.substr(1, s.size() - 2));
  return s;
}

}  // namespace

namespace {

// The header "frame,time,<label>_x,<label>_y,<label>_z,…": the labels.
std::vector<std::string> read_csv_header(const text::Line& line, const std::string& file,
                                         std::vector<std::string_view>& header) {
  header = text::split_fields(line.text, ',');
  for (std::string_view& name : header) name = clean(name);
  const std::size_t header_line = line.number;
  if (header.size() < 2 || !iequals(header[0], "frame") || !iequals(header[1], "time"))
    throw file_error(file, at(header_line, 1), "expected the header to start with \"frame,time\"");
  if ((header.size() - 2) % 3 != 0)
    throw file_error(file, at(header_line, header.size()),
                     "header has " + std::to_string(header.size()) +
                         " columns, expected frame, time and three (x, y, z) per marker");
  std::vector<std::string> labels;
  for (std::size_t c = 2; c < header.size(); c += 3) {
    const char* suffixes[3] = {"_x", "_y", "_z"};
    const std::string_view label = header[c].substr(0, header[c].size() >= 2 ? header[c].size() - 2 : 0);
    for (int k = 0; k < 3; ++k) {
      const std::string_view name = header[c + static_cast<std::size_t>(k)];
      if (!iends_with(name, suffixes[k]) || name.size() < 3 || name.substr(0, name.size() - 2) != label)
        throw file_error(file, at(header_line, c + static_cast<std::size_t>(k) + 1),
                         "column is \"" + std::string(name) + "\", expected \"" +
                             (label.empty() ? std::string("<label>") : std::string(label)) + suffixes[k] + "\"");
    }
    labels.emplace_back(label);
  }
  return labels;
}

// Row t (`line`): frame number, time (into times[t], increasing), then x y z per marker (empty or NaN =
// missing).
void read_csv_row(const text::Line& line, std::size_t t, const std::string& file, std::vector<double>& times,
                  MarkerSequence& out) {
  const std::size_t n = out.labels.size();
  text::FieldCursor cursor(line.text, ',');
  auto next_field = [&cursor] { return clean(cursor.next()); };
  double frame_number;
  const std::string_view frame_field = next_field();
  if (!parse_number(frame_field, frame_number) || !std::isfinite(frame_number))
    throw file_error(file, at(line.number, cursor.column()),
                     "frame is \"" + std::string(frame_field) + "\", expected a number");
  const std::string_view time_field = next_field();
  if (!parse_number(time_field, times[t]) || !std::isfinite(times[t]))
    throw file_error(file, at(line.number, cursor.column()),
                     "time is \"" + std::string(time_field) + "\", expected a number (seconds)");
  if (t > 0 && !(times[t] > times[t - 1]))
    throw file_error(file, at(line.number, cursor.column()),
                     "time " + std::string(time_field) +
                         " does not increase (previous row: " + std::to_string(times[t - 1]) + ")");
  float* row = out.positions.row(static_cast<Eigen::Index>(t)).data();
  for (std::size_t m = 0; m < n; ++m) {
    float xyz[3];
    bool missing = false;
    for (int c = 0; c < 3; ++c) {
      const std::string_view field = next_field();
      if (field.empty()) {
        missing = true;
        continue;
      }
      if (!parse_number(field, xyz[c]))
        throw file_error(file, at(line.number, cursor.column()),
                         "\"" + std::string(field) + "\" (" + out.labels[m] + "_" + "xyz"[c] +
                             ") is not a number, expected a coordinate in mm, empty or NaN");
      if (std::isnan(xyz[c]))
        missing = true;
      else if (std::isinf(xyz[c]))
        throw file_error(file, at(line.number, cursor.column()),
                         std::string(field) + " (" + out.labels[m] + "_" + "xyz"[c] +
                             ") is infinite, expected a coordinate in mm, empty or NaN");
    }
    if (missing) continue;
    for (int c = 0; c < 3; ++c) row[3 * m + c] = xyz[c];
    out.observed(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(m)) = 1;
  }
}

// The rate from the time column, which must be uniformly spaced: each step within half the median step of
// it (the median, so a dropped frame cannot hide by stretching the mean). At least 2 frames.
double uniform_rate_of(const std::vector<double>& times, const std::vector<text::Line>& lines,
                       const std::string& file) {
  const std::size_t frames = times.size();
  const double mean_step = (times.back() - times.front()) / static_cast<double>(frames - 1);
  std::vector<double> steps(frames - 1);
  for (std::size_t t = 1; t < frames; ++t) steps[t - 1] = times[t] - times[t - 1];
  std::vector<double> sorted = steps;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double median_step = sorted[sorted.size() / 2];
  for (std::size_t t = 1; t < frames; ++t) {
    const double step = steps[t - 1];
    if (std::abs(step - median_step) > 0.5 * median_step)
      throw file_error(file, at(lines[t + 1].number, 2),
                       "time step " + std::to_string(step) + " s differs from the median step " +
                           std::to_string(median_step) +
                           " s by more than half: frames are not evenly spaced");
  }
  double rate = 1.0 / mean_step;
  if (std::abs(rate - std::round(rate)) <= 1e-3 * rate) rate = std::round(rate);
  return rate;
}

}  // namespace

MarkerSequence read_marker_csv(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string data = read_file_bytes(path);

  // Lines, blank ones dropped.
  std::vector<text::Line> lines = text::split_lines(data);
  std::erase_if(lines, [](const text::Line& line) { return clean(line.text).empty(); });
  if (lines.empty())
    throw file_error(file, "line 1", "empty file, expected a header \"frame,time,<label>_x,…\"");

  // Header.
  std::vector<std::string_view> header;
  std::vector<std::string> labels = read_csv_header(lines[0], file, header);

  // Rows: exact width, checked before allocating.
  const std::size_t width = header.size();
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::size_t fields =
        1 + static_cast<std::size_t>(std::count(lines[i].text.begin(), lines[i].text.end(), ','));
    if (fields != width)
      throw file_error(file, "line " + std::to_string(lines[i].number),
                       "row has " + std::to_string(fields) + " fields, expected " + std::to_string(width) +
                           " (as many as the header)");
  }
  const std::size_t frames = lines.size() - 1;
  if (frames > 2147483647u) throw file_error(file, "", "too many rows");
  MarkerSequence out = MarkerSequence::with_size(static_cast<int>(frames), std::move(labels), 120.0);
  std::vector<double> times(frames);

  for (std::size_t t = 0; t < frames; ++t) read_csv_row(lines[t + 1], t, file, times, out);

  if (frames >= 2) out.rate_hz = uniform_rate_of(times, lines, file);
  return out;
}

}  // namespace dh
