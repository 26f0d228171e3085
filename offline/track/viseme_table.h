// Viseme table: which of the model's visemes (the scan labels: a e E i o O u y 2 9 f s S m neutral) each
// phoneme looks like, and how strongly each class of phonemes imposes its shape on its neighbours
// (Cohen & Massaro 1993 dominance parameters, see coarticulation.h). Shipped as data in assets/visemes/
// (fr.visemes, the default, and en.visemes for ARPAbet / MFA English IPA); users can pass their own.
//
// File format (UTF-8 text, one entry per line, fields separated by blanks, `#` starts a comment):
//
//   class <name> <viseme> <dominance α> <θ anticipation, 1/s> <θ carry-over, 1/s> <exponent c> <hold h>
//   phonemes <class> <symbol> <symbol> …
//
// Every class names one viseme label of the model. The class named `silence` is required: silences
// (empty labels, pauses) and unknown symbols get it. A symbol (normalised by phoneme_symbol.h) may belong to
// one class only. Dominance and exponent > 0, θ ≥ 0, hold in [0, 1].
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace dh {

struct VisemeClass {
  std::string name;
  std::string viseme;        // a label of the model's viseme table (DenseModel::visemes)
  double dominance = 1;      // α_s: magnitude of the dominance function
  double theta_before = 10;  // θ←, 1/s: how far ahead the class is anticipated (small = far)
  double theta_after = 10;   // θ→, 1/s: how long it carries over after the segment
  double exponent = 1;       // c
  double hold = 0;           // fraction of the segment's half-duration at full dominance (0 = the plain
                             // Cohen–Massaro peak at the centre, 1 = flat over the whole segment)
  std::size_t line = 0;
};

struct VisemeTable {
  std::vector<VisemeClass> classes;
  std::map<std::string, int> symbols;  // normalised symbol -> index into classes
  int silence = -1;                    // index of the `silence` class
  std::string source;                  // the file, for messages

  // Index of the class of `label` ("" = silence), or -1 when the symbol is unknown. Tries the normalised
  // symbol, then without secondary articulations (phoneme_symbol.h).
  int class_of(const std::string& label) const;
};

// Throws dh::Error "FILE: at line L: …" for malformed lines, unknown keywords, a class defined twice, a
// symbol in two classes, `phonemes` naming an undefined class, or no `silence` class.
VisemeTable read_viseme_table(const std::filesystem::path& path);

}  // namespace dh
