// A private X server (Xvfb) for the window tests: started on a free display number (Xvfb picks it and
// writes it to a pipe: -displayfd), stopped when the object goes. The test command installs Xvfb
// (tools/install-deps.sh); without it the constructor throws and the test fails, it does not skip.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <stdexcept>
#include <string>

namespace dh::test {

class XvfbDisplay {
 public:
  explicit XvfbDisplay(const std::string& screen = "1600x1000x24") {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
    const std::string fd = std::to_string(fds[1]);
    const std::string screen_arg = screen;
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::close(fds[0]);
      ::execlp("Xvfb", "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", screen_arg.c_str(), "-nolisten", "tcp",
               "-noreset", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(fds[1]);
    std::string number;
    char c;
    while (::read(fds[0], &c, 1) == 1 && c != '\n') number += c;
    ::close(fds[0]);
    if (number.empty()) {
      stop();
      throw std::runtime_error("Xvfb did not start (Debian: apt-get install xvfb)");
    }
    display_ = ":" + number;
  }
  ~XvfbDisplay() { stop(); }
  XvfbDisplay(const XvfbDisplay&) = delete;
  XvfbDisplay& operator=(const XvfbDisplay&) = delete;

  const std::string& display() const { return display_; }
  // The environment prefix for a command run in this display, with SDL's audio kept off the sound card.
  std::string environment() const { return "DISPLAY=" + display_ + " SDL_AUDIODRIVER=dummy "; }

 private:
  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  pid_t pid_ = -1;
  std::string display_;
};

}  // namespace dh::test
