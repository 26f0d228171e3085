#include "track/track_csv.h"

#include <charconv>
#include <cmath>
#include <string>
#include <string_view>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/text_fields.h"

namespace dh {

namespace {

std::string at(std::size_t line, std::size_t column) {
  return "line " + std::to_string(line) + (column ? ", column " + std::to_string(column) : "");
}

double number(std::string_view field, const std::string& file, std::size_t line, std::size_t column,
              const std::string& what) {
  double v = 0;
  if (!text::parse_number(field, v) || !std::isfinite(v))
    throw file_error(file, at(line, column),
                     what + " is '" + std::string(field) + "', expected a finite number");
  return v;
}

}  // namespace

Track read_track_csv(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string data = read_file_bytes(path);
  std::vector<text::Line> lines = text::split_lines(data);
  std::erase_if(lines, [](const text::Line& l) { return text::trim(l.text).empty(); });
  if (lines.empty())
    throw file_error(file, "line 1", "empty file; expected a header `time,<modes>[,phoneme]`");

  std::vector<std::string_view> header = text::split_fields(lines[0].text, ',');
  for (auto& h : header) h = text::trim(h);
  if (header[0] != "time")
    throw file_error(file, at(lines[0].number, 1),
                     "expected the first column to be `time`, got '" + std::string(header[0]) + "'");
  const bool has_phoneme = header.size() > 1 && header.back() == "phoneme";
  const std::size_t q = header.size() - 1 - (has_phoneme ? 1 : 0);
  Track track;
  for (std::size_t k = 0; k < q; ++k) {
    if (header[1 + k].empty()) throw file_error(file, at(lines[0].number, 2 + k), "empty column name");
    track.mode_names.emplace_back(header[1 + k]);
  }
  const std::size_t frames = lines.size() - 1;
  if (frames == 0) throw file_error(file, at(lines[0].number + 1, 0), "no frames after the header");
  track.times.resize(static_cast<Eigen::Index>(frames));
  track.coefficients.resize(static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(q));
  if (has_phoneme) track.phonemes.resize(frames);

  for (std::size_t t = 0; t < frames; ++t) {
    const text::Line& line = lines[t + 1];
    const std::vector<std::string_view> cells = text::split_fields(line.text, ',');
    if (cells.size() != header.size())
      throw file_error(file, at(line.number, 0),
                       "expected " + std::to_string(header.size()) + " values (as many as the header), got " +
                           std::to_string(cells.size()));
    const auto row = static_cast<Eigen::Index>(t);
    track.times[row] = number(text::trim(cells[0]), file, line.number, 1, "time");
    if (t > 0 && !(track.times[row] > track.times[row - 1]))
      throw file_error(file, at(line.number, 1),
                       "times must increase (previous row: " + std::to_string(track.times[row - 1]) + " s)");
    for (std::size_t k = 0; k < q; ++k)
      track.coefficients(row, static_cast<Eigen::Index>(k)) =
          static_cast<float>(number(text::trim(cells[1 + k]), file, line.number, 2 + k, track.mode_names[k]));
    if (has_phoneme) track.phonemes[t] = std::string(text::trim(cells.back()));
  }
  track.rate_hz = uniform_rate(track.times);
  return track;
}

void write_track_csv(const std::filesystem::path& path, const Track& track) {
  check_track(track, path.string());
  std::string text = "time";
  for (const auto& name : track.mode_names) {
    if (name.find_first_of(",\"\n\r") != std::string::npos)
      throw Error(path.string() + ": mode name '" + name + "' holds a comma, quote or line break");
    text += "," + name;
  }
  text += track.has_phonemes() ? ",phoneme\n" : "\n";
  char cell[64];
  auto append = [&](auto value) {  // shortest text that reads back to the same double / float
    const auto [end, ec] = std::to_chars(cell, cell + sizeof cell, value);
    text.append(cell, end);
  };
  for (int t = 0; t < track.frame_count(); ++t) {
    append(track.times[t]);
    for (int k = 0; k < track.mode_count(); ++k) {
      text += ',';
      append(track.coefficients(t, k));
    }
    if (track.has_phonemes()) {
      const std::string& p = track.phonemes[static_cast<size_t>(t)];
      if (p.find_first_of(",\"\n\r") != std::string::npos)
        throw Error(path.string() + ": frame " + std::to_string(t) + ": phoneme '" + p +
                    "' holds a comma, quote or line break");
      text += "," + p;
    }
    text += "\n";
  }
  write_file_atomic(path, text);
}

}  // namespace dh
