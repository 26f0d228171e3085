#include "formats/text_fields.h"

#include <algorithm>
#include <cctype>
#include <cstring>

namespace dh::text {

std::vector<Line> split_lines(std::string_view data) {
  std::vector<Line> lines;
  std::size_t start = 0;
  std::size_t number = 1;
  while (start < data.size()) {
    // memchr: a plain find is several times slower on the 100 MB files of a long capture.
    const void* found = std::memchr(data.data() + start, '\n', data.size() - start);
    const std::size_t end =
        found ? static_cast<std::size_t>(static_cast<const char*>(found) - data.data()) : data.size();
    std::string_view text = data.substr(start, end - start);
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
    lines.push_back({text, number++});
    start = end + 1;
  }
  return lines;
}

std::string_view trim(std::string_view s) {
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

bool iends_with(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  const std::string_view tail = s.substr(s.size() - suffix.size());
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(tail[i])) != std::tolower(static_cast<unsigned char>(suffix[i])))
      return false;
  return true;
}

bool iequals(std::string_view a, std::string_view b) { return a.size() == b.size() && iends_with(a, b); }

std::vector<std::string_view> split_words(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

std::vector<std::string_view> split_fields(std::string_view s, char separator) {
  std::vector<std::string_view> fields;
  FieldCursor cursor(s, separator);
  const std::size_t count = 1 + static_cast<std::size_t>(std::count(s.begin(), s.end(), separator));
  fields.reserve(count);
  for (std::size_t i = 0; i < count; ++i) fields.push_back(cursor.next());
  return fields;
}

}  // namespace dh::text
