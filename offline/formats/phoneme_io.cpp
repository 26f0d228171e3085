// Phoneme timelines: HTK .lab, MBROLA .pho and CSV readers, the dispatch by extension, silence labels and
// the checks every reader shares. The TextGrid reader is in textgrid.cpp.
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/phoneme_io.h"
#include "formats/text_fields.h"

namespace dh {

namespace {

std::string line_place(std::size_t line) {
  return "line " + std::to_string(line);
}

double field_number(std::string_view field, const std::string& file, std::size_t line, const char* what) {
  double v = 0;
  if (!text::parse_number(field, v) || !std::isfinite(v))
    throw file_error(file, line_place(line),
                     std::string("expected ") + what + ", got '" + std::string(field) + "'");
  return v;
}

PhonemeTimeline finish(PhonemeTimeline out, const std::string& file) {
  if (out.intervals.empty()) throw file_error(file, "", "no phonemes in the file");
  check_timeline(out);
  return out;
}

}  // namespace

std::string normalise_silence(const std::string& label) {
  const std::string t(text::trim(label));
  if (t.empty() || t == "sil" || t == "sp" || t == "spn" || t == "_" || t == "#" || t == "SIL" ||
      t == "<sil>")
    return "";
  return t;
}

void check_timeline(const PhonemeTimeline& timeline) {
  const std::string& file = timeline.source;
  if (timeline.intervals.empty()) throw file_error(file, "", "no phoneme intervals");
  for (std::size_t i = 0; i < timeline.intervals.size(); ++i) {
    const PhonemeInterval& iv = timeline.intervals[i];
    const std::string place = iv.line ? line_place(iv.line) : "interval " + std::to_string(i + 1);
    if (!std::isfinite(iv.start) || !std::isfinite(iv.end))
      throw file_error(file, place, "expected finite times");
    if (!(iv.end > iv.start))
      throw file_error(file, place,
                       "interval '" + iv.label + "' ends (" + std::to_string(iv.end) +
                           " s) before it starts (" + std::to_string(iv.start) + " s); expected start < end");
    if (i > 0 && iv.start < timeline.intervals[i - 1].end - 1e-6) {
      const PhonemeInterval& prev = timeline.intervals[i - 1];
      throw file_error(file, place,
                       "interval '" + iv.label + "' starts at " + std::to_string(iv.start) +
                           " s, before the previous one ('" + prev.label + "', " +
                           std::to_string(prev.start) + "-" + std::to_string(prev.end) +
                           " s) ends; expected sorted, non-overlapping intervals");
    }
  }
}

PhonemeTimeline read_htk_lab(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string data = read_file_bytes(path);
  PhonemeTimeline out;
  out.source = file;
  for (const text::Line& line : text::split_lines(data)) {
    const std::vector<std::string_view> f = text::split_words(line.text);
    if (f.empty()) continue;
    if (f.size() < 3)
      throw file_error(file, line_place(line.number),
                       "expected `start end label` (times in 100 ns units), got '" +
                           std::string(text::trim(line.text)) + "'");
    const double start = field_number(f[0], file, line.number, "a start time in 100 ns units");
    const double end = field_number(f[1], file, line.number, "an end time in 100 ns units");
    const std::string label = normalise_silence(std::string(f[2]));
    out.end = std::max(out.end, end * 1e-7);     // a trailing silence's end too
    if (label.empty() && end > start) continue;  // silence
    out.intervals.push_back({start * 1e-7, end * 1e-7, label, line.number});
  }
  return finish(std::move(out), file);
}

PhonemeTimeline read_mbrola_pho(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string data = read_file_bytes(path);
  PhonemeTimeline out;
  out.source = file;
  double t = 0;
  for (const text::Line& line : text::split_lines(data)) {
    std::string_view s = line.text.substr(0, line.text.find(';'));
    const std::vector<std::string_view> f = text::split_words(s);
    if (f.empty()) continue;
    if (f.size() < 2)
      throw file_error(
          file, line_place(line.number),
          "expected `phoneme duration_ms [position% F0]…`, got '" + std::string(text::trim(s)) + "'");
    const double ms = field_number(f[1], file, line.number, "a duration in ms");
    if (!(ms > 0))
      throw file_error(file, line_place(line.number),
                       "expected a positive duration in ms, got " + std::string(f[1]));
    if (f.size() % 2 != 0)
      throw file_error(file, line_place(line.number),
                       "expected pitch targets in pairs (position% F0) after the duration");
    for (std::size_t k = 2; k < f.size(); ++k) field_number(f[k], file, line.number, "a pitch target number");
    const std::string label = normalise_silence(std::string(f[0]));
    if (!label.empty()) out.intervals.push_back({t, t + ms * 1e-3, label, line.number});
    t += ms * 1e-3;
  }
  out.end = t;  // a trailing pause's end too
  return finish(std::move(out), file);
}

PhonemeTimeline read_phoneme_csv(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string data = read_file_bytes(path);
  PhonemeTimeline out;
  out.source = file;
  bool first = true;
  for (const text::Line& line : text::split_lines(data)) {
    if (text::trim(line.text).empty()) continue;
    std::vector<std::string_view> f = text::split_fields(line.text, ',');
    for (auto& x : f) x = text::trim(x);
    if (first && f.size() == 3 && text::iequals(f[0], "start") && text::iequals(f[1], "end")) {
      first = false;
      continue;
    }
    first = false;
    if (f.size() != 3)
      throw file_error(file, line_place(line.number),
                       "expected 3 fields `start,end,phoneme` (seconds), got " + std::to_string(f.size()));
    const double start = field_number(f[0], file, line.number, "a start time in seconds");
    const double end = field_number(f[1], file, line.number, "an end time in seconds");
    const std::string label = normalise_silence(std::string(f[2]));
    out.end = std::max(out.end, end);  // a trailing silence's end too
    if (label.empty() && end > start) continue;
    out.intervals.push_back({start, end, label, line.number});
  }
  return finish(std::move(out), file);
}

namespace {

std::string shortest(double v) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, end);
}

}  // namespace

void write_phoneme_timeline(const std::filesystem::path& path, const PhonemeTimeline& timeline) {
  const std::string name = path.filename().string();
  if (text::iends_with(name, ".TextGrid")) return write_textgrid(path, timeline, "phones", timeline.end);
  check_timeline(timeline);
  // A trailing silence (timeline.end past the last interval) is written as one, so that reading the file
  // back gives the same end.
  const double last = timeline.intervals.back().end, end = timeline_end(timeline);
  const bool trailing = end > last + 1e-9;
  std::string out;
  if (text::iends_with(name, ".lab")) {
    for (const auto& iv : timeline.intervals)
      out += std::to_string(std::llround(iv.start * 1e7)) + " " + std::to_string(std::llround(iv.end * 1e7)) +
             " " + iv.label + "\n";
    if (trailing)
      out +=
          std::to_string(std::llround(last * 1e7)) + " " + std::to_string(std::llround(end * 1e7)) + " sil\n";
  } else if (text::iends_with(name, ".pho")) {
    double t = 0;
    for (const auto& iv : timeline.intervals) {
      if (iv.start > t + 1e-9) out += "_ " + shortest((iv.start - t) * 1e3) + "\n";
      out += iv.label + " " + shortest((iv.end - iv.start) * 1e3) + "\n";
      t = iv.end;
    }
    if (trailing) out += "_ " + shortest((end - last) * 1e3) + "\n";
  } else if (text::iends_with(name, ".csv")) {
    out = "start,end,phoneme\n";
    for (const auto& iv : timeline.intervals)
      out += shortest(iv.start) + "," + shortest(iv.end) + "," + iv.label + "\n";
    if (trailing) out += shortest(last) + "," + shortest(end) + ",sil\n";
  } else {
    throw Error(path.string() +
                ": unknown phoneme timeline format; expected .TextGrid, .lab (HTK), .pho (MBROLA) or .csv");
  }
  write_file_atomic(path, out);
}

PhonemeTimeline read_phoneme_timeline(const std::filesystem::path& path, const std::string& tier) {
  const std::string name = path.filename().string();
  if (text::iends_with(name, ".TextGrid")) return read_textgrid(path, tier);
  if (text::iends_with(name, ".lab")) return read_htk_lab(path);
  if (text::iends_with(name, ".pho")) return read_mbrola_pho(path);
  if (text::iends_with(name, ".csv")) return read_phoneme_csv(path);
  throw Error(path.string() +
              ": unknown phoneme timeline format; expected .TextGrid, .lab (HTK), .pho (MBROLA) or .csv");
}

}  // namespace dh
