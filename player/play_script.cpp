#include "play_script.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "common/error.h"

namespace dh {

namespace {

// Argument shape of each command: how many arguments, and which must be numbers.
struct Signature {
  int min_args, max_args;
  bool numeric;  // every argument is a number
};

const std::map<std::string, Signature>& signatures() {
  static const std::map<std::string, Signature> table = {
      {"wait", {1, 1, true}},    {"set", {2, 2, false}},      {"viseme", {1, 1, false}},
      {"reset", {0, 0, false}},  {"play", {0, 0, false}},     {"pause", {0, 0, false}},
      {"seek", {1, 1, true}},    {"speed", {1, 1, true}},     {"loop", {1, 2, false}},
      {"camera", {1, 1, false}}, {"orbit", {3, 3, true}},     {"toggle", {2, 2, false}},
      {"resize", {2, 2, true}},  {"minimize", {0, 0, false}}, {"restore", {0, 0, false}},
      {"say", {1, 1, false}},    {"report", {0, 0, false}},   {"screenshot", {1, 1, false}},
      {"step", {1, 1, true}},    {"heatscale", {1, 1, true}}, {"quit", {0, 0, false}}};
  return table;
}

double number(const std::string& word, const std::string& where) {
  try {
    size_t used = 0;
    const double v = std::stod(word, &used);
    if (used == word.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw Error(where + "expected a number, got '" + word + "'");
}

std::vector<std::string> split_words(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// The command-specific rules beyond the argument count (ranges, names).
void check_arguments(ScriptCommand& c, const std::string& where) {
  if (c.name == "set") c.numbers = {number(c.args[1], where)};
  if (c.name == "wait" && (c.numbers[0] < 1 || c.numbers[0] != std::floor(c.numbers[0])))
    throw Error(where + "wait takes a whole number of frames ≥ 1, got " + c.args[0]);
  if (c.name == "step" && c.numbers[0] != std::floor(c.numbers[0]))
    throw Error(where + "step takes a whole number of frames (negative: back), got " + c.args[0]);
  if (c.name == "heatscale" && !(c.numbers[0] >= 0.5 && c.numbers[0] <= 20))
    throw Error(where + "heatscale takes the heat map's full scale, 0.5 to 20 mm, got " + c.args[0]);
  if (c.name == "resize" && (c.numbers[0] < 16 || c.numbers[1] < 16 || c.numbers[0] > 16384 || c.numbers[1] > 16384))
    throw Error(where + "resize takes a width and a height of 16 to 16384 pixels");
  if (c.name == "loop" && !(c.args.size() == 1 && c.args[0] == "off")) {
    if (c.args.size() != 2) throw Error(where + "loop takes A B (seconds) or `off`");
    c.numbers = {number(c.args[0], where), number(c.args[1], where)};
    if (c.numbers[0] >= c.numbers[1]) throw Error(where + "loop needs A < B, got " + c.args[0] + " " + c.args[1]);
  }
  if (c.name == "toggle") {
    static const std::vector<std::string> names = {"texture", "wireframe", "markers", "heatmap", "ui"};
    if (std::find(names.begin(), names.end(), c.args[0]) == names.end())
      throw Error(where + "toggle takes texture, wireframe, markers, heatmap or ui, got '" + c.args[0] + "'");
    if (c.args[1] != "on" && c.args[1] != "off") throw Error(where + "toggle " + c.args[0] + " takes on or off");
  }
}

}  // namespace

std::vector<ScriptCommand> parse_script(const std::string& text, const std::string& source) {
  std::vector<ScriptCommand> commands;
  std::istringstream in(text);
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::vector<std::string> words = split_words(line);
    if (words.empty()) continue;
    const std::string where = source + ": at line " + std::to_string(line_number) + ": ";
    ScriptCommand c;
    c.name = words[0];
    c.line = line_number;
    const auto sig = signatures().find(c.name);
    if (sig == signatures().end()) throw Error(where + "unknown command '" + c.name + "'");
    if (c.name == "say") {  // the rest of the line, as written
      const auto start = line.find_first_not_of(" \t", line.find("say") + 3);
      if (start == std::string::npos) throw Error(where + "say needs a text");
      c.args = {line.substr(start)};
    } else {
      c.args.assign(words.begin() + 1, words.end());
    }
    const int n = int(c.args.size());
    if (n < sig->second.min_args || n > sig->second.max_args)
      throw Error(where + c.name + " takes " + std::to_string(sig->second.min_args) +
                  (sig->second.max_args != sig->second.min_args ? " to " + std::to_string(sig->second.max_args) : "") +
                  " argument(s), got " + std::to_string(n));
    if (sig->second.numeric)
      for (const auto& a : c.args) c.numbers.push_back(number(a, where));
    check_arguments(c, where);
    commands.push_back(std::move(c));
  }
  return commands;
}

std::vector<ScriptCommand> read_script(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open the script");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_script(text.str(), path.string());
}

}  // namespace dh
