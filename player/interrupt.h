// What a signal does to a densehead run: SIGINT or SIGTERM stops it with one line on stderr and exit
// status 128 + signal, leaving no partial file and no earlier output replaced; a file-size limit
// (`ulimit -f`) is a write error like a full disk, not a silent death by SIGXFSZ.
//
// Outside an InterruptScope the handler removes the temporaries of the files being written (AtomicFile)
// and exits at once: build, sparse and synth write every output through a temporary renamed at the end, so
// what they wrote before (and what an earlier run wrote) stays as it was. Inside a scope (render's frame
// loop) it only records the signal: the loop calls throw_if_interrupted() between frames, and the
// exception unwinds through the destructors that remove its staging folders. A second signal exits at once.
#pragma once

#include "common/error.h"

namespace dh {

class Interrupted : public Error {
 public:
  explicit Interrupted(int signal);
  int signal() const { return signal_; }

 private:
  int signal_;
};

// SIGINT and SIGTERM handlers, SIGXFSZ ignored (a write past the limit then fails with EFBIG).
void install_interrupt_handlers();

// Whether a signal came inside an InterruptScope; throw_if_interrupted() throws Interrupted then.
bool interrupt_pending();
void throw_if_interrupted();

class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
};

// "interrupted by SIGINT" and the like.
const char* interrupt_message(int signal);

}  // namespace dh
