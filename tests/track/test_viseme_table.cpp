// Phoneme symbol normalisation (track/phoneme_symbol.h) and the viseme tables (track/viseme_table.h): the
// bundled tables cover the French MFA phone set, ARPAbet and the English MFA file, name only the sample's
// visemes, and a malformed table is an error naming the file and the line.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <string>

#include "common/error.h"
#include "formats/phoneme_io.h"
#include "track/phoneme_symbol.h"
#include "track/viseme_table.h"

namespace fs = std::filesystem;
using namespace dh;

namespace {

VisemeTable bundled(const std::string& name) {
  return read_viseme_table(fs::path(DENSEHEAD_SOURCE_DIR) / "assets/visemes" / (name + ".visemes"));
}

std::string class_name(const VisemeTable& t, const std::string& symbol) {
  const int c = t.class_of(symbol);
  return c < 0 ? "?" : t.classes[size_t(c)].name;
}

void table_error(const std::string& text, std::initializer_list<std::string> fragments) {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "viseme_table";
  fs::create_directories(dir);
  const fs::path path = dir / "bad.visemes";
  std::ofstream(path, std::ios::trunc) << text;
  try {
    read_viseme_table(path);
    FAIL("no error for: " << text);
  } catch (const Error& e) {
    const std::string message = e.what();
    INFO(message);
    CHECK(message.find(path.string()) != std::string::npos);
    for (const auto& f : fragments) CHECK(message.find(f) != std::string::npos);
  }
}

}  // namespace

TEST_CASE("phoneme symbols: stress, length, ties, ɡ and nasal vowels normalised, case kept") {
  CHECK(normalise_phoneme(" AH0 ") == "AH");
  CHECK(normalise_phoneme("ER1") == "ER");
  CHECK(normalise_phoneme("aː") == "a");
  CHECK(normalise_phoneme("ˈa") == "a");
  CHECK(normalise_phoneme("i:") == "i");
  CHECK(normalise_phoneme("t͡ʃ") == "tʃ");
  CHECK(normalise_phoneme("\u0261") == "g");
  CHECK(normalise_phoneme("a\u0303") == "\u00E3");   // NFC
  CHECK(normalise_phoneme("ɑ\u0303") == "ɑ\u0303");  // no precomposed form
  CHECK(normalise_phoneme("E") != normalise_phoneme("e"));
  CHECK(normalise_phoneme("a2") == "a2");  // digits are stress marks only after ARPAbet capitals
  CHECK(strip_secondary("tʲ") == "t");
  CHECK(strip_secondary("n\u0329") == "n");
}

TEST_CASE("viseme tables: the bundled ones name only the sample's visemes and cover their phone sets") {
  const std::set<std::string> sample = {"a", "e", "E", "i", "o", "O", "u",      "y",
                                        "2", "9", "f", "s", "S", "m", "neutral"};
  const VisemeTable fr = bundled("fr"), en = bundled("en");
  for (const VisemeTable* t : {&fr, &en})
    for (const VisemeClass& c : t->classes)
      CHECK_MESSAGE(sample.count(c.viseme), c.name << " -> " << c.viseme);
  // The French MFA model's phone set (IPA), espeak-ng names and X-SAMPA.
  for (const char* p : {"a", "ɑ", "e",  "ɛ", "i", "o", "ɔ", "u", "y", "ø",  "œ",  "ə",  "ɑ̃",  "ɛ̃",  "ɔ̃", "œ̃",
                        "p", "b", "t",  "d", "k", "ɡ", "c", "ɟ", "f", "v",  "s",  "z",  "ʃ",  "ʒ",  "m", "mʲ",
                        "n", "ɲ", "ŋ",  "l", "ʎ", "ʁ", "j", "w", "ɥ", "tʲ", "O~", "A~", "E~", "W~", "W", "Y",
                        "Z", "S", "n^", "N", "@", "R", "H", "2", "9", "a~", "o~", "e~", "9~"})
    CHECK_MESSAGE(fr.class_of(p) >= 0, p);
  CHECK(class_name(fr, "p") == "bilabial");
  CHECK(class_name(fr, "mʲ") == "bilabial");
  CHECK(class_name(fr, "ɔ̃") == class_name(fr, "O~"));
  CHECK(class_name(fr, "ʃ") == class_name(fr, "S"));
  CHECK(class_name(fr, "") == "silence");
  // ARPAbet, with and without stress digits.
  for (const char* p :
       {"AA1", "AE0", "AH0", "AO1", "AW2", "AY1", "B",   "CH",  "D", "DH", "EH1", "ER0", "EY1",
        "F",   "G",   "HH",  "IH0", "IY1", "JH",  "K",   "L",   "M", "N",  "NG",  "OW1", "OY1",
        "P",   "R",   "S",   "SH",  "T",   "TH",  "UH1", "UW1", "V", "W",  "Y",   "Z",   "ZH"})
    CHECK_MESSAGE(en.class_of(p) >= 0, p);
  // Every phone of the MFA English IPA file.
  const PhonemeTimeline t =
      read_textgrid(fs::path(DENSEHEAD_SOURCE_DIR) / "tests/data/mfa-english/mfa_michael.TextGrid");
  for (const auto& iv : t.intervals) CHECK_MESSAGE(en.class_of(iv.label) >= 0, iv.label);
  CHECK(en.class_of("QQ") == -1);
}

TEST_CASE("viseme tables: malformed tables name the file, the line and what was expected") {
  table_error("class silence neutral 1 30 30 1\n", {"line 1", "8 fields"});
  table_error("class silence neutral x 30 30 1 0\n", {"line 1", "dominance is 'x'"});
  table_error("class silence neutral 1 30 30 1 2\n", {"line 1", "hold in [0, 1]"});
  table_error("class silence neutral 0 30 30 1 0\n", {"line 1", "dominance > 0"});
  table_error("class silence neutral 1 30 30 1 0\nclass silence m 1 1 1 1 0\n", {"line 2", "defined twice"});
  table_error("class silence neutral 1 30 30 1 0\nphonemes round u\n",
              {"line 2", "class 'round' is not defined"});
  table_error(
      "class silence neutral 1 30 30 1 0\nclass a a 1 1 1 1 0\nclass b m 1 1 1 1 0\nphonemes a x\nphonemes b "
      "x\n",
      {"line 5", "'x' is already in class 'a' (line 4)"});
  table_error("viseme a a\n", {"line 1", "unknown keyword 'viseme'"});
  table_error("class a a 1 1 1 1 0\n", {"no `class silence"});
}
