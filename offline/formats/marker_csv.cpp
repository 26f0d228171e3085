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

namespace dh {

namespace {

std::string at(std::size_t line, std::size_t column) {
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

bool iends_with(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) return false;
  return true;
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && iends_with(a, b);
}

// Blanks and one pair of surrounding double quotes removed.
std::string_view clean(std::string_view s) {
  auto strip = [](std::string_view v) {
    while (!v.empty() && (v.front() == ' ' || v.front() == '\t' || v.front() == '\r')) v.remove_prefix(1);
    while (!v.empty() && (v.back() == ' ' || v.back() == '\t' || v.back() == '\r')) v.remove_suffix(1);
    return v;
  };
  s = strip(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = strip(s.substr(1, s.size() - 2));
  return s;
}

template <class T>
bool parse(std::string_view s, T& value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return !s.empty() && ec == std::errc() && end == s.data() + s.size();
}

struct Line {
  std::string_view text;
  std::size_t number;
};

}  // namespace

MarkerSequence read_marker_csv(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string data = read_file_bytes(path);

  // Lines, blank ones dropped.
  std::vector<Line> lines;
  for (std::size_t start = 0, number = 1; start < data.size(); ++number) {
    const void* found = std::memchr(data.data() + start, '\n', data.size() - start);
    const std::size_t end =
        found ? static_cast<std::size_t>(static_cast<const char*>(found) - data.data()) : data.size();
    const std::string_view text(data.data() + start, end - start);
    if (!clean(text).empty()) lines.push_back({text, number});
    start = end + 1;
  }
  if (lines.empty()) throw file_error(file, "line 1", "empty file, expected a header \"frame,time,<label>_x,…\"");

  // Header.
  std::vector<std::string_view> header;
  for (std::size_t start = 0;;) {
    const std::string_view text = lines[0].text;
    const std::size_t comma = text.find(',', start);
    header.push_back(clean(text.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  const std::size_t header_line = lines[0].number;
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
  const std::size_t n = labels.size();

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

  for (std::size_t t = 0; t < frames; ++t) {
    const Line& line = lines[t + 1];
    std::string_view rest = line.text;
    std::size_t column = 0;
    auto next_field = [&]() {
      const std::size_t comma = rest.find(',');
      const std::string_view field = rest.substr(0, comma);
      rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
      ++column;
      return clean(field);
    };
    double frame_number;
    const std::string_view frame_field = next_field();
    if (!parse(frame_field, frame_number) || !std::isfinite(frame_number))
      throw file_error(file, at(line.number, column),
                       "frame is \"" + std::string(frame_field) + "\", expected a number");
    const std::string_view time_field = next_field();
    if (!parse(time_field, times[t]) || !std::isfinite(times[t]))
      throw file_error(file, at(line.number, column),
                       "time is \"" + std::string(time_field) + "\", expected a number (seconds)");
    if (t > 0 && !(times[t] > times[t - 1]))
      throw file_error(file, at(line.number, column),
                       "time " + std::string(time_field) + " does not increase (previous row: " +
                           std::to_string(times[t - 1]) + ")");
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
        if (!parse(field, xyz[c]))
          throw file_error(file, at(line.number, column),
                           "\"" + std::string(field) + "\" (" + out.labels[m] + "_" + "xyz"[c] +
                               ") is not a number, expected a coordinate in mm, empty or NaN");
        if (std::isnan(xyz[c])) missing = true;
        else if (std::isinf(xyz[c]))
          throw file_error(file, at(line.number, column),
                           std::string(field) + " (" + out.labels[m] + "_" + "xyz"[c] +
                               ") is infinite, expected a coordinate in mm, empty or NaN");
      }
      if (missing) continue;
      for (int c = 0; c < 3; ++c) row[3 * m + c] = xyz[c];
      out.observed(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(m)) = 1;
    }
  }

  // Rate from the time column, which must be uniformly spaced: each step within half the median step of it
  // (the median, so a dropped frame cannot hide by stretching the mean).
  if (frames >= 2) {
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
                             std::to_string(median_step) + " s by more than half: frames are not evenly spaced");
    }
    double rate = 1.0 / mean_step;
    if (std::abs(rate - std::round(rate)) <= 1e-3 * rate) rate = std::round(rate);
    out.rate_hz = rate;
  }
  return out;
}

}  // namespace dh
