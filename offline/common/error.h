// Errors a user can cause (bad file, wrong option, degenerate data) are thrown as dh::Error with a message
// that names the file, the place and what was expected. Programmer errors are assertions.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace dh {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "FILE: at PLACE: MESSAGE", the one shape every reader uses, so messages read alike.
// A wrong value of one option of a library call. `option()` names the field of the options struct (e.g.
// "rigid_pattern"); the message says what is wrong with the value and names no command-line flag, so a
// command can put its own flag in front (player/command.h: naming_flags) and a window can show it as is.
class OptionError : public Error {
 public:
  OptionError(std::string option, const std::string& message) : Error(message), option_(std::move(option)) {}
  const std::string& option() const { return option_; }

 private:
  std::string option_;
};

inline Error file_error(const std::string& file, const std::string& place, const std::string& message) {
  return Error(file + ": " + (place.empty() ? "" : "at " + place + ": ") + message);
}

}  // namespace dh
