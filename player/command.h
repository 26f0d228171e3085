// Subcommands register themselves here (one file per subcommand, player/cmd_<name>.cpp), so main() knows
// none of them by name and `densehead --help` lists exactly what is built.
//
//   static const dh::CommandRegistration registration{{"synth", "Write the sample dataset", 10, setup}};
//
// `setup` adds the subcommand's options to the CLI11 app and returns the function to run once parsed.
#pragma once

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <functional>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/error.h"

namespace dh {

struct Command {
  std::string name;
  std::string summary;
  int order = 100;  // position in --help: the order a user meets the stages in
  std::function<std::function<int()>(CLI::App& app)> setup;
};

std::vector<Command>& command_registry();

// The library names no flags: its dh::OptionError names the options field. Runs `work`; such an error about a
// field listed in `flags` ({field, flag}) comes out as "FLAG: message", naming the flag the user typed.
template <class Work>
auto naming_flags(std::initializer_list<std::pair<const char*, const char*>> flags, Work&& work)
    -> decltype(work()) {
  try {
    return work();
  } catch (const OptionError& e) {
    for (const auto& [field, flag] : flags)
      if (e.option() == field) throw Error(std::string(flag) + ": " + e.what());
    throw;
  }
}

// Checks for numeric options that say what they expect ("expected a number > 0, got '-3'"): CLI11's own
// PositiveNumber prints its range as "0.000000 to 17976931348623157…" (three hundred digits). They check the
// text, before it is converted, so "-1" is refused for an unsigned option too.
inline CLI::Validator number_check(const char* expected, bool (*accepts)(double)) {
  return CLI::Validator(
      [expected, accepts](std::string& text) -> std::string {
        double value = 0;
        try {
          std::size_t used = 0;
          value = std::stod(text, &used);
          if (used != text.size()) throw std::invalid_argument(text);
        } catch (const std::exception&) {
          return std::string("expected a number ") + expected + ", got '" + text + "'";
        }
        return accepts(value) ? std::string()
                              : std::string("expected a number ") + expected + ", got " + text;
      },
      expected);
}
inline const CLI::Validator kPositive = number_check("> 0", [](double v) { return v > 0; });
inline const CLI::Validator kNonNegative = number_check(">= 0", [](double v) { return v >= 0; });
inline const CLI::Validator kFraction = number_check("in (0, 1]", [](double v) { return v > 0 && v <= 1; });

// A file name ending in `extension` (any case): the format is the program's, and a file called .obj or
// .jpg holding a GLB or a PNG would mislead whoever opens it.
inline CLI::Validator file_extension(std::string extension) {
  return CLI::Validator(
      [extension](std::string& name) -> std::string {
        const bool ends = name.size() > extension.size() &&
                          std::equal(extension.rbegin(), extension.rend(), name.rbegin(),
                                     [](char a, char b) { return std::tolower(a) == std::tolower(b); });
        return ends ? std::string() : "expected a file name ending in " + extension + ", got '" + name + "'";
      },
      "*" + extension);
}

struct CommandRegistration {
  explicit CommandRegistration(Command command) { command_registry().push_back(std::move(command)); }
};

}  // namespace dh
