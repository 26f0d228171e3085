// Phoneme symbols from different conventions brought to one spelling, so that one viseme table entry
// matches what Montreal Forced Aligner (IPA, ARPAbet), Praat users (X-SAMPA, IPA), espeak-ng and MBROLA
// write for the same sound.
#pragma once

#include <string>
#include <vector>

namespace dh {

// The key a symbol is looked up by:
// - trimmed; stress marks ˈ ˌ removed; ARPAbet stress digits removed (AH0, ER1 -> AH, ER);
// - length marks ː ˑ and a final ASCII ':' (X-SAMPA, espeak-ng) removed; tie bars ◌͡◌ ◌͜◌ removed;
// - IPA ɡ (U+0261) written as ASCII g; a + U+0303, e + U+0303, o + U+0303 composed (NFC: ã ẽ õ), other nasal
//   vowels (ɑ̃ ɛ̃ ɔ̃ œ̃) kept as base + U+0303 (they have no precomposed form, so that is their NFC);
// - case is kept (X-SAMPA `E` and `e` differ).
std::string normalise_phoneme(const std::string& symbol);

// A looser key for a second lookup: secondary articulations (ʲ ʷ ˠ ˤ ʰ) and the syllabic mark removed
// (tʲ -> t, n̩ -> n). Applied to normalise_phoneme's output.
std::string strip_secondary(const std::string& key);

}  // namespace dh
