// Numbers into text: printf-style formatting into a std::string, the one helper for messages and reports
// that need a number in a fixed form (GCC 12 has no std::format). The compiler checks the arguments
// against the pattern.
#pragma once

#include <string>

namespace dh {

std::string format(const char* pattern, ...) __attribute__((format(printf, 1, 2)));

}  // namespace dh
