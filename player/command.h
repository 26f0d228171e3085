// Subcommands register themselves here (one file per subcommand, player/cmd_<name>.cpp), so main() knows
// none of them by name and `densehead --help` lists exactly what is built.
//
//   static const dh::CommandRegistration registration{{"synth", "Write the sample dataset", 10, setup}};
//
// `setup` adds the subcommand's options to the CLI11 app and returns the function to run once parsed.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace dh {

struct Command {
  std::string name;
  std::string summary;
  int order = 100;  // position in --help: the order a user meets the stages in
  std::function<std::function<int()>(CLI::App& app)> setup;
};

std::vector<Command>& command_registry();

struct CommandRegistration {
  explicit CommandRegistration(Command command) { command_registry().push_back(std::move(command)); }
};

}  // namespace dh
