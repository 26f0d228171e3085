// Runs a shell command the way a user would, for tests of the densehead program: exit code and the combined
// stdout + stderr. (One helper for every test area; tests/<area>/ files include "common/run_command.h".)
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace dh::test {

struct CommandResult {
  int exit_code = -1;  // the command's exit status; -1 when it did not exit normally (signal)
  std::string output;  // stdout and stderr together
};

inline CommandResult run_command(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) throw std::runtime_error("popen failed for: " + command);
  CommandResult result;
  std::array<char, 4096> buffer{};
  while (const size_t n = fread(buffer.data(), 1, buffer.size(), pipe))
    result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// Runs `command` (through /bin/sh, which execs its last command, so the signal reaches the program) and
// sends it `signal` once its combined output contains `trigger`: an interruption at a known point of the
// run. exit_code as above; `signalled` tells whether the trigger was seen (and the signal sent).
struct InterruptedResult {
  CommandResult result;
  bool signalled = false;
};

inline InterruptedResult run_command_interrupted(const std::string& command, const std::string& trigger,
                                                 int signal) {
  const std::string shell_command = "exec " + command;  // built before fork: no allocation in the child
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::dup2(fds[1], STDERR_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    ::execl("/bin/sh", "sh", "-c", shell_command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  InterruptedResult out;
  std::array<char, 4096> buffer{};
  ssize_t n;
  while ((n = ::read(fds[0], buffer.data(), buffer.size())) > 0) {
    out.result.output.append(buffer.data(), static_cast<size_t>(n));
    if (!out.signalled && out.result.output.find(trigger) != std::string::npos) {
      ::kill(pid, signal);
      out.signalled = true;
    }
  }
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  out.result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

// The same, but the signal is sent once the program has opened the named pipe `fifo` for reading (it is
// given as one of its input files): a point inside the run, after what it read before that file, for a
// command that prints nothing on the way. The pipe is then closed (the program would read end of file).
// `signalled` is false when the program ended without opening it. The output goes through FIFO.log.
inline InterruptedResult run_command_interrupted_on_open(const std::string& command, const std::string& fifo,
                                                         int signal) {
  const std::string log = fifo + ".log";  // the output, read once the program has ended
  const std::string logged = "exec " + command + " > '" + log + "' 2>&1";
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", logged.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  InterruptedResult out;
  int status = 0;
  for (;;) {  // open(O_WRONLY | O_NONBLOCK) on a pipe fails with ENXIO until a reader has it open
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) {
      ::kill(pid, signal);
      out.signalled = true;
      ::close(fd);
      break;
    }
    if (errno != ENXIO) throw std::runtime_error("cannot open the pipe " + fifo);
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      out.result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      break;
    }
    ::usleep(2000);
  }
  if (out.signalled) {
    ::waitpid(pid, &status, 0);
    out.result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  if (std::FILE* f = std::fopen(log.c_str(), "rb")) {
    std::array<char, 4096> buffer{};
    while (const size_t n = std::fread(buffer.data(), 1, buffer.size(), f)) out.result.output.append(buffer.data(), n);
    std::fclose(f);
  }
  std::remove(log.c_str());
  return out;
}

}  // namespace dh::test
