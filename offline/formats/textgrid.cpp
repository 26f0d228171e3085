// Praat TextGrid, read (long and short text forms) and write (long form). Praat's own reader takes a text
// file as a flat sequence of numbers, "texts" (`""` = one quote) and <flags>; everything else (keys such
// as `xmin =`, `item [1]:`, `!` comments) is commentary. So one tokenizer serves both forms.
// Format: https://www.fon.hum.uva.nl/praat/manual/TextGrid_file_formats.html
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/phoneme_io.h"
#include "formats/text_fields.h"

namespace dh {

namespace {

struct Token {
  enum Kind { Number, Text, Flag } kind;
  std::string value;
  std::size_t line;
};

std::vector<Token> tokenize(std::string_view s) {
  std::vector<Token> tokens;
  std::size_t line = 1;
  auto is_digit = [](char c) { return c >= '0' && c <= '9'; };
  for (std::size_t i = 0; i < s.size();) {
    const char c = s[i];
    if (c == '\n') {
      ++line, ++i;
    } else if (c == '!') {  // comment to the end of the line
      while (i < s.size() && s[i] != '\n') ++i;
    } else if (c == '"') {
      const std::size_t start_line = line;
      std::string text;
      for (++i;; ++i) {
        if (i >= s.size()) {
          tokens.push_back({Token::Text, "\x01unterminated", start_line});
          return tokens;
        }
        if (s[i] == '"') {
          if (i + 1 < s.size() && s[i + 1] == '"') {
            text += '"', ++i;
            continue;
          }
          ++i;
          break;
        }
        if (s[i] == '\n') ++line;
        text += s[i];
      }
      tokens.push_back({Token::Text, std::move(text), start_line});
    } else if (c == '<') {
      const std::size_t end = s.find('>', i);
      const std::size_t stop = end == std::string_view::npos ? s.size() : end + 1;
      tokens.push_back({Token::Flag, std::string(s.substr(i, stop - i)), line});
      i = stop;
    } else if (c == '[') {  // `[1]`: a comment
      const std::size_t end = s.find_first_of("]\n", i);
      i = end == std::string_view::npos || s[end] == '\n' ? i + 1 : end + 1;
    } else if (is_digit(c) || ((c == '-' || c == '+' || c == '.') && i + 1 < s.size() &&
                               (is_digit(s[i + 1]) || s[i + 1] == '.'))) {
      const bool after_word =
          i > 0 && (std::isalpha(static_cast<unsigned char>(s[i - 1])) || s[i - 1] == '_');
      std::size_t j = i + 1;
      while (j < s.size() && (is_digit(s[j]) || s[j] == '.' || s[j] == 'e' || s[j] == 'E' ||
                              ((s[j] == '-' || s[j] == '+') && (s[j - 1] == 'e' || s[j - 1] == 'E'))))
        ++j;
      if (!after_word) tokens.push_back({Token::Number, std::string(s.substr(i, j - i)), line});
      i = j;
    } else {
      ++i;
    }
  }
  return tokens;
}

// Reads the tokens in order, with errors that name the line of the token (or the end of the file).
struct Reader {
  const std::vector<Token>& tokens;
  const std::string& file;
  std::size_t next = 0;

  const Token& take(Token::Kind kind, const char* what) {
    if (next >= tokens.size()) throw file_error(file, "end of file", std::string("expected ") + what);
    const Token& t = tokens[next];
    if (t.kind == Token::Text && t.value == "\x01unterminated")
      throw file_error(file, "line " + std::to_string(t.line), "a text (\"…\") is not closed");
    if (t.kind != kind)
      throw file_error(file, "line " + std::to_string(t.line),
                       std::string("expected ") + what + ", got " +
                           (t.kind == Token::Text ? "\"" + t.value + "\"" : t.value));
    ++next;
    return t;
  }
  double number(const char* what) {
    const Token& t = take(Token::Number, what);
    double v = 0;
    if (!text::parse_number(std::string_view(t.value), v) || !std::isfinite(v))
      throw file_error(file, "line " + std::to_string(t.line),
                       std::string("expected ") + what + ", got " + t.value);
    return v;
  }
  long count(const char* what) {
    const std::size_t line = next < tokens.size() ? tokens[next].line : 0;
    const double v = number(what);
    if (v < 0 || v != std::floor(v) || v > 1e9)
      throw file_error(file, "line " + std::to_string(line),
                       std::string("expected ") + what + " (a whole number >= 0)");
    return static_cast<long>(v);
  }
};

bool tier_matches(const std::string& name, const std::string& wanted) {
  if (name == wanted) return true;
  const std::string suffix = " - " + wanted;  // MFA: "<speaker> - phones"
  return name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

PhonemeTimeline read_textgrid(const std::filesystem::path& path, const std::string& tier) {
  const std::string file = path.string();
  const std::string data = text::to_utf8(read_file_bytes(path), file);
  const std::vector<Token> tokens = tokenize(data);
  Reader in{tokens, file};
  if (tokens.empty())
    throw file_error(file, "line 1", "empty file; expected a Praat TextGrid (File type = \"ooTextFile\")");
  const Token& type = in.take(Token::Text, "File type = \"ooTextFile\"");
  if (type.value.rfind("ooTextFile", 0) != 0)
    throw file_error(file, "line " + std::to_string(type.line),
                     "expected File type = \"ooTextFile\", got \"" + type.value + "\"");
  const Token& object = in.take(Token::Text, "Object class = \"TextGrid\"");
  if (object.value.rfind("TextGrid", 0) != 0)
    throw file_error(file, "line " + std::to_string(object.line),
                     "expected Object class = \"TextGrid\", got \"" + object.value + "\"");
  in.number("the TextGrid's xmin");
  in.number("the TextGrid's xmax");
  const Token& exists = in.take(Token::Flag, "<exists> (tiers)");
  std::vector<std::string> names;
  PhonemeTimeline out;
  out.source = file;
  bool found = false;
  const long tiers = exists.value == "<exists>" ? in.count("the number of tiers") : 0;
  for (long k = 0; k < tiers; ++k) {
    const Token& kind = in.take(Token::Text, "a tier class (\"IntervalTier\" or \"TextTier\")");
    const std::string name = in.take(Token::Text, "the tier's name").value;
    in.number("the tier's xmin");
    const double tier_end = in.number("the tier's xmax");
    const long size = in.count("the number of intervals or points");
    const bool intervals = kind.value == "IntervalTier";
    if (!intervals && kind.value != "TextTier")
      throw file_error(file, "line " + std::to_string(kind.line),
                       "expected \"IntervalTier\" or \"TextTier\", got \"" + kind.value + "\"");
    const bool chosen = !found && tier_matches(name, tier);
    if (chosen && !intervals)
      throw file_error(file, "line " + std::to_string(kind.line),
                       "tier \"" + name + "\" is a point tier (TextTier); expected an interval tier");
    names.push_back(name);
    for (long i = 0; i < size; ++i) {
      const std::size_t line = in.next < tokens.size() ? tokens[in.next].line : 0;
      PhonemeInterval iv;
      iv.line = line;
      iv.start = in.number(intervals ? "an interval's xmin" : "a point's time");
      if (intervals) iv.end = in.number("an interval's xmax");
      iv.label =
          normalise_silence(in.take(Token::Text, intervals ? "an interval's text" : "a point's mark").value);
      if (chosen) out.intervals.push_back(std::move(iv));
    }
    if (chosen) found = true, out.tier = name, out.end = tier_end;
  }
  if (!found) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "\"" : ", \"") + n + "\"";
    throw file_error(file, "",
                     "no interval tier named \"" + tier + "\" or \"<speaker> - " + tier +
                         "\" (tiers: " + (list.empty() ? "none" : list) + ")");
  }
  // Praat writes silence as empty intervals; drop them (a gap is silence too).
  std::erase_if(out.intervals, [](const PhonemeInterval& iv) { return iv.label.empty(); });
  if (out.intervals.empty()) throw file_error(file, "", "tier \"" + out.tier + "\" has only silence");
  check_timeline(out);
  return out;
}

namespace {

std::string praat_text(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string seconds(double t) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", t);
  return buffer;
}

}  // namespace

void write_textgrid(const std::filesystem::path& path, const PhonemeTimeline& timeline,
                    const std::string& tier, double xmax) {
  check_timeline(timeline);
  std::vector<PhonemeInterval> all;  // gaps filled with silence, from min(0, first start)
  const double begin = std::min(0.0, timeline.intervals.front().start);
  double t = begin;
  for (const auto& iv : timeline.intervals) {
    if (iv.start > t) all.push_back({t, iv.start, "", 0});
    all.push_back({std::max(t, iv.start), iv.end, iv.label, 0});
    t = iv.end;
  }
  if (xmax > t) all.push_back({t, xmax, "", 0});
  const double end = std::max(xmax, t);
  std::string s = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = " + seconds(begin) +
                  "\nxmax = " + seconds(end) +
                  "\ntiers? <exists>\nsize = 1\nitem []:\n    item [1]:\n        class = \"IntervalTier\"\n"
                  "        name = " +
                  praat_text(tier) + "\n        xmin = " + seconds(begin) +
                  "\n        xmax = " + seconds(end) +
                  "\n        intervals: size = " + std::to_string(all.size()) + "\n";
  for (std::size_t i = 0; i < all.size(); ++i)
    s += "        intervals [" + std::to_string(i + 1) + "]:\n            xmin = " + seconds(all[i].start) +
         "\n            xmax = " + seconds(all[i].end) + "\n            text = " + praat_text(all[i].label) +
         "\n";
  write_file_atomic(path, s);
}

}  // namespace dh
