// The densehead program as a user meets it: --help, unknown commands, exit codes.
#include <doctest/doctest.h>

#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace {
struct Run {
  int exit_code;
  std::string output;  // stdout + stderr
};

Run run_densehead(const std::string& arguments) {
  const std::string command = std::string(DENSEHEAD_BINARY) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::string output;
  std::array<char, 4096> buffer{};
  while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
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
