// Line and field splitting for the delimited text formats (TRC: tabs, marker CSV: commas). Views into the
// file's bytes, never copies; line numbers are 1-based, as error messages give them.
#pragma once

#include <charconv>
#include <cstddef>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace dh::text {

struct Line {
  std::string_view text;  // without the line break and without a trailing '\r'
  std::size_t number;     // 1-based
};

// Every line of `data`, blank ones included (a final line break does not start another line).
std::vector<Line> split_lines(std::string_view data);

// The bytes of a text file as UTF-8: a UTF-8 BOM dropped, UTF-16 LE or BE with BOM converted, anything else
// as it is. Throws dh::Error naming `file` and the byte offset for broken UTF-16.
std::string to_utf8(const std::string& bytes, const std::string& file);

// `s` without leading and trailing spaces, tabs and carriage returns.
std::string_view trim(std::string_view s);

// ASCII case-insensitive comparisons.
bool iequals(std::string_view a, std::string_view b);
bool iends_with(std::string_view s, std::string_view suffix);

// The blank-separated words of `s` (runs of spaces and tabs separate; no empty words).
std::vector<std::string_view> split_words(std::string_view s);

// All fields of `s` split at `separator` (n separators give n + 1 fields).
std::vector<std::string_view> split_fields(std::string_view s, char separator);

// Fields of one line, one at a time, counting them so that errors can name the column (1-based).
class FieldCursor {
 public:
  FieldCursor(std::string_view line, char separator) : rest_(line), separator_(separator) {}
  // The next field (empty once the line is used up).
  std::string_view next() {
    const std::size_t end = rest_.find(separator_);
    const std::string_view field = rest_.substr(0, end);
    rest_ = end == std::string_view::npos ? std::string_view() : rest_.substr(end + 1);
    ++column_;
    return field;
  }
  std::size_t column() const { return column_; }  // of the field `next` returned last
  bool done() const { return rest_.empty(); }      // nothing but (possibly) one empty field left

 private:
  std::string_view rest_;
  char separator_;
  std::size_t column_ = 0;
};

// The whole of `s` as a number (a leading '+' allowed; from_chars also takes "nan" and "inf").
template <class T>
bool parse_number(std::string_view s, T& value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return !s.empty() && ec == std::errc() && end == s.data() + s.size();
}

}  // namespace dh::text
