// densehead: one program, one subcommand per stage (see `densehead --help`).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "command.h"
#include "common/error.h"
#include "interrupt.h"

namespace dh {
std::vector<Command>& command_registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace dh

int main(int argc, char** argv) {
  dh::install_interrupt_handlers();
  CLI::App app{
      "densehead " DENSEHEAD_VERSION
      " - dense 3D talking heads from a marker capture and a few static scans\n"
      "(Densification of sparse speech modes, paper §3-§4). Run `densehead <command> --help` for details."};
  app.require_subcommand(1);
  app.set_version_flag("--version", DENSEHEAD_VERSION);

  auto& commands = dh::command_registry();
  std::stable_sort(commands.begin(), commands.end(),
                   [](const dh::Command& a, const dh::Command& b) { return a.order < b.order; });
  std::vector<std::function<int()>> runners(commands.size());
  std::vector<CLI::App*> subcommands;
  for (size_t i = 0; i < commands.size(); ++i) {
    CLI::App* sub = app.add_subcommand(commands[i].name, commands[i].summary);
    runners[i] = commands[i].setup(*sub);
    subcommands.push_back(sub);
  }

  const bool named = argc > 1 && argv[1][0] != '-';
  if (named && std::none_of(commands.begin(), commands.end(),
                            [&](const dh::Command& c) { return c.name == argv[1]; })) {
    std::fprintf(stderr, "densehead: error: unknown command '%s'; `densehead --help` lists the commands\n",
                 argv[1]);
    return 1;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // A wrong command line is a user's error like a bad file: the same form and exit status.
    const std::string command = named ? std::string(argv[1]) : std::string();
    std::fprintf(stderr, "densehead: error: %s%s (`densehead %s%s--help` lists the options)\n",
                 command.empty() ? "" : (command + ": ").c_str(), e.what(), command.c_str(),
                 command.empty() ? "" : " ");
    return 1;
  }
  try {
    for (size_t i = 0; i < subcommands.size(); ++i)
      if (subcommands[i]->parsed()) return runners[i]();
  } catch (const dh::Interrupted& e) {
    std::fprintf(stderr, "densehead: %s\n", e.what());
    return 128 + e.signal();
  } catch (const dh::Error& e) {
    std::fprintf(stderr, "densehead: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "densehead: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
