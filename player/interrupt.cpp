// Signals of a densehead run (see interrupt.h).
#include "interrupt.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>

#include "common/atomic_file.h"

namespace dh {
namespace {

std::atomic<int> cooperative{0};       // InterruptScopes alive
std::atomic<int> pending_signal{0};    // recorded inside a scope

void write_stderr(const char* text) {
  const ssize_t ignored = ::write(STDERR_FILENO, text, std::strlen(text));
  (void)ignored;
}

extern "C" void on_signal(int signal) {
  if (cooperative.load() > 0 && pending_signal.exchange(signal) == 0) return;  // the loop stops at its next check
  // Only async-signal-safe calls from here: unlink(2), write(2), _exit(2).
  remove_pending_temporaries();
  write_stderr("\ndensehead: ");
  write_stderr(interrupt_message(signal));
  write_stderr(": stopped; no partial file left, earlier outputs untouched\n");
  ::_exit(128 + signal);
}

}  // namespace

Interrupted::Interrupted(int signal)
    : Error(std::string(interrupt_message(signal)) + ": stopped; no partial file left, earlier outputs untouched"),
      signal_(signal) {}

const char* interrupt_message(int signal) {
  switch (signal) {
    case SIGINT: return "interrupted by SIGINT";
    case SIGTERM: return "interrupted by SIGTERM";
    default: return "interrupted by a signal";
  }
}

void install_interrupt_handlers() {
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // a signal recorded inside a scope must not fail a write with EINTR
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::signal(SIGXFSZ, SIG_IGN);
}

bool interrupt_pending() { return pending_signal.load() != 0; }

void throw_if_interrupted() {
  if (const int s = pending_signal.load()) throw Interrupted(s);
}

InterruptScope::InterruptScope() { ++cooperative; }
InterruptScope::~InterruptScope() { --cooperative; }

}  // namespace dh
