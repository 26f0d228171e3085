#include "track/viseme_table.h"

#include <cmath>
#include <string_view>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/text_fields.h"
#include "track/phoneme_symbol.h"

namespace dh {

namespace {

VisemeClass parse_class(const std::vector<std::string>& f, const std::string& file, std::size_t line) {
  const std::string place = "line " + std::to_string(line);
  if (f.size() != 8)
    throw file_error(file, place,
                     "expected `class <name> <viseme> <dominance> <theta_anticipation> <theta_carryover> "
                     "<exponent> <hold>` (8 fields), got " +
                         std::to_string(f.size()));
  double v[5];
  const char* names[5] = {"dominance", "theta_anticipation", "theta_carryover", "exponent", "hold"};
  for (int k = 0; k < 5; ++k)
    if (!text::parse_number(std::string_view(f[3 + k]), v[k]) || !std::isfinite(v[k]))
      throw file_error(file, place, std::string(names[k]) + " is '" + f[3 + k] + "', expected a number");
  if (!(v[0] > 0) || !(v[3] > 0)) throw file_error(file, place, "expected dominance > 0 and exponent > 0");
  if (v[1] < 0 || v[2] < 0) throw file_error(file, place, "expected theta >= 0 (1/s)");
  if (v[4] < 0 || v[4] > 1) throw file_error(file, place, "expected hold in [0, 1]");
  return {f[1], f[2], v[0], v[1], v[2], v[3], v[4], line};
}

}  // namespace

int VisemeTable::class_of(const std::string& label) const {
  if (text::trim(label).empty()) return silence;
  const std::string key = normalise_phoneme(label);
  if (auto it = symbols.find(key); it != symbols.end()) return it->second;
  if (auto it = symbols.find(strip_secondary(key)); it != symbols.end()) return it->second;
  return -1;
}

VisemeTable read_viseme_table(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string data = read_file_bytes(path);
  VisemeTable table;
  table.source = file;
  std::map<std::string, int> by_name;
  std::map<std::string, std::size_t> symbol_line;
  for (const text::Line& line : text::split_lines(data)) {
    std::vector<std::string> f;
    for (std::string_view w : text::split_words(line.text.substr(0, line.text.find('#')))) f.emplace_back(w);
    if (f.empty()) continue;
    const std::string place = "line " + std::to_string(line.number);
    if (f[0] == "class") {
      VisemeClass c = parse_class(f, file, line.number);
      if (by_name.count(c.name))
        throw file_error(file, place,
                         "class '" + c.name + "' is defined twice (first at line " +
                             std::to_string(table.classes[size_t(by_name[c.name])].line) + ")");
      by_name[c.name] = static_cast<int>(table.classes.size());
      if (c.name == "silence") table.silence = static_cast<int>(table.classes.size());
      table.classes.push_back(std::move(c));
    } else if (f[0] == "phonemes") {
      if (f.size() < 3) throw file_error(file, place, "expected `phonemes <class> <symbol> …`");
      const auto it = by_name.find(f[1]);
      if (it == by_name.end())
        throw file_error(file, place, "class '" + f[1] + "' is not defined (define it with `class` above)");
      for (std::size_t k = 2; k < f.size(); ++k) {
        const std::string key = normalise_phoneme(f[k]);
        if (auto s = table.symbols.find(key); s != table.symbols.end() && s->second != it->second)
          throw file_error(file, place,
                           "symbol '" + f[k] + "' is already in class '" +
                               table.classes[size_t(s->second)].name + "' (line " +
                               std::to_string(symbol_line[key]) + ")");
        table.symbols[key] = it->second;
        symbol_line.emplace(key, line.number);
      }
    } else {
      throw file_error(file, place, "unknown keyword '" + f[0] + "'; expected `class` or `phonemes`");
    }
  }
  if (table.silence < 0)
    throw file_error(file, "", "no `class silence …` line; expected one for pauses and unknown symbols");
  return table;
}

}  // namespace dh
