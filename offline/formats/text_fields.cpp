#include "formats/text_fields.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <string>

#include "common/error.h"

namespace dh::text {

namespace {

void append_utf8(std::string& out, char32_t c) {
  if (c < 0x80) {
    out += static_cast<char>(c);
  } else if (c < 0x800) {
    out += static_cast<char>(0xC0 | (c >> 6));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    out += static_cast<char>(0xE0 | (c >> 12));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (c >> 18));
    out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  }
}

}  // namespace

std::string to_utf8(const std::string& bytes, const std::string& file) {
  const auto b = [&](std::size_t i) { return static_cast<unsigned char>(bytes[i]); };
  if (bytes.size() >= 3 && b(0) == 0xEF && b(1) == 0xBB && b(2) == 0xBF) return bytes.substr(3);
  const bool le = bytes.size() >= 2 && b(0) == 0xFF && b(1) == 0xFE,
             be = bytes.size() >= 2 && b(0) == 0xFE && b(1) == 0xFF;
  if (!le && !be) return bytes;
  if (bytes.size() % 2 != 0) throw file_error(file, "end of file", "odd number of bytes in a UTF-16 file");
  std::string out;
  out.reserve(bytes.size() / 2);
  auto unit = [&](std::size_t i) -> char32_t { return le ? b(i) | (b(i + 1) << 8) : (b(i) << 8) | b(i + 1); };
  for (std::size_t i = 2; i < bytes.size(); i += 2) {
    char32_t c = unit(i);
    if (c >= 0xD800 && c < 0xDC00) {  // surrogate pair
      if (i + 3 >= bytes.size() || unit(i + 2) < 0xDC00 || unit(i + 2) >= 0xE000)
        throw file_error(file, "byte " + std::to_string(i), "broken UTF-16 surrogate pair");
      c = 0x10000 + ((c - 0xD800) << 10) + (unit(i + 2) - 0xDC00);
      i += 2;
    }
    append_utf8(out, c);
  }
  return out;
}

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
