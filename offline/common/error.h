// Errors a user can cause (bad file, wrong option, degenerate data) are thrown as dh::Error with a message
// that names the file, the place and what was expected. Programmer errors are assertions.
#pragma once

#include <stdexcept>
#include <string>

namespace dh {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "FILE: at PLACE: MESSAGE", the one shape every reader uses, so messages read alike.
inline Error file_error(const std::string& file, const std::string& place, const std::string& message) {
  return Error(file + ": " + (place.empty() ? "" : "at " + place + ": ") + message);
}

}  // namespace dh
