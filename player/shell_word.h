// A word as a POSIX shell reads it back, for the commands the program prints (`densehead demo`'s steps) and
// those it hands to the shell (ffmpeg's).
#pragma once

#include <string>

namespace dh {

// `word` as it is when it holds only characters no shell treats specially, else in single quotes (a quote
// inside as '\'').
inline std::string shell_word(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                             "0123456789_./:=,+-@%") == std::string::npos;
  if (plain) return word;
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

}  // namespace dh
