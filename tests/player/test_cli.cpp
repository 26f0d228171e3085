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
  CHECK(none.exit_code == 1);
  CHECK(none.output.find("densehead: error:") != std::string::npos);
  const Run unknown = run_densehead("no-such-command");
  CHECK(unknown.exit_code == 1);
  CHECK(unknown.output.find("densehead: error: unknown command 'no-such-command'") != std::string::npos);
}

TEST_CASE(
    "a wrong option is a user's error: densehead: error:, the command, the flag, what was expected, exit 1") {
  struct Case {
    const char* arguments;
    const char* expected;
  };
  for (const Case& c :
       {Case{"render --model m.glb --track t.csv --out o --fps -3",
             "render: --fps: expected a number > 0, got -3"},
        Case{"sparse --markers m.c3d --out s.json --variance 0",
             "--variance: expected a number in (0, 1], got 0"},
        Case{"sparse --markers m.c3d --out s.json --modes 500", "--modes: Value 500 not in range 1 to 64"},
        Case{"synth --out d --seed -1", "synth: --seed: expected a number >= 0, got -1"},
        Case{"build --threads x --markers m.c3d --scans s --out o.glb",
             "--threads: expected a number >= 0, got 'x'"},
        Case{"track --model m.glb --out t.csv --no-such-flag",
             "track: The following argument was not expected: --no-such-flag"}}) {
    const Run run = run_densehead(c.arguments);
    INFO(c.arguments << ": " << run.output);
    CHECK(run.exit_code == 1);
    CHECK(run.output.find(std::string("densehead: error: ")) != std::string::npos);
    CHECK(run.output.find(c.expected) != std::string::npos);
  }
}
