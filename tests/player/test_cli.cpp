// The densehead program as a user meets it: --help, unknown commands, exit codes.
#include <doctest/doctest.h>

#include <string>

#include "common/run_command.h"

namespace {
using Run = dh::test::CommandResult;

Run run_densehead(const std::string& arguments) {
  return dh::test::run_command(std::string(DENSEHEAD_BINARY) + " " + arguments);
}
}  // namespace

TEST_CASE("densehead --help lists the subcommands and exits 0") {
  const Run run = run_densehead("--help");
  CHECK(run.exit_code == 0);
  CHECK(run.output.find("Subcommands:") != std::string::npos);
  CHECK(run.output.find("demo") != std::string::npos);
}

TEST_CASE("densehead with no or an unknown subcommand fails with a message") {
  const Run none = run_densehead("");
  CHECK(none.exit_code != 0);
  const Run unknown = run_densehead("no-such-command");
  CHECK(unknown.exit_code != 0);
  CHECK(unknown.output.find("no-such-command") != std::string::npos);
}
