#include "track/phoneme_symbol.h"

#include <cctype>
#include <string_view>

#include "formats/text_fields.h"

namespace dh {

namespace {

void erase_all(std::string& s, std::string_view what) {
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at))
    s.erase(at, what.size());
}

void replace_all(std::string& s, std::string_view what, std::string_view with) {
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + with.size()))
    s.replace(at, what.size(), with);
}

}  // namespace

std::string normalise_phoneme(const std::string& symbol) {
  std::string s(text::trim(symbol));
  for (std::string_view mark : {"\u02C8", "\u02CC", "\u02D0", "\u02D1", "\u0361", "\u035C", "'", "\""})
    erase_all(s, mark);
  replace_all(s, "\u0261", "g");
  replace_all(s, "a\u0303", "\u00E3");
  replace_all(s, "e\u0303", "\u1EBD");
  replace_all(s, "o\u0303", "\u00F5");
  while (s.size() > 1 && s.back() == ':') s.pop_back();
  // ARPAbet: uppercase letters + one stress digit.
  if (s.size() >= 2 && std::isdigit(static_cast<unsigned char>(s.back()))) {
    bool upper = true;
    for (std::size_t i = 0; i + 1 < s.size(); ++i)
      upper = upper && std::isupper(static_cast<unsigned char>(s[i]));
    if (upper) s.pop_back();
  }
  return s;
}

std::string strip_secondary(const std::string& key) {
  std::string s = key;
  for (std::string_view mark : {"\u02B2", "\u02B7", "\u02E0", "\u02E4", "\u02B0", "\u0329"})
    erase_all(s, mark);
  return s;
}

}  // namespace dh
