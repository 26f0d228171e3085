// Phoneme timeline readers (formats/phoneme_io.h): real Montreal Forced Aligner TextGrids (long and short
// text forms, copied into tests/data/mfa-english, MIT), hand-written files with known intervals in every
// format and encoding, the TextGrid writer's round trip, and every bad input throwing dh::Error that names
// the file, the line and what was expected.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/phoneme_io.h"

namespace fs = std::filesystem;
using dh::PhonemeTimeline;

namespace {

fs::path data_dir() {
  return fs::path(DENSEHEAD_SOURCE_DIR) / "tests/data/mfa-english";
}

fs::path save(const std::string& bytes, const std::string& name) {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "phoneme_io";
  fs::create_directories(dir);
  const fs::path path = dir / name;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  return path;
}

void check_error(const std::string& text, const std::string& name,
                 std::initializer_list<std::string> fragments, const std::string& tier = "phones") {
  const fs::path path = save(text, name);
  try {
    dh::read_phoneme_timeline(path, tier);
    FAIL("no error for " << name);
  } catch (const dh::Error& e) {
    const std::string message = e.what();
    INFO(message);
    CHECK(message.find(path.string()) != std::string::npos);
    for (const std::string& f : fragments) CHECK(message.find(f) != std::string::npos);
  }
}

// UTF-16 with BOM, from ASCII/UTF-8 text holding only characters below U+10000 (enough for the tests).
std::string utf16(const std::string& utf8, bool little_endian) {
  std::u32string code_points;
  for (std::size_t i = 0; i < utf8.size();) {
    const unsigned char c = static_cast<unsigned char>(utf8[i]);
    const int n = c < 0x80 ? 1 : c < 0xE0 ? 2 : 3;
    char32_t cp = n == 1 ? c : n == 2 ? c & 0x1F : c & 0x0F;
    for (int k = 1; k < n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(utf8[i + k]) & 0x3F);
    code_points += cp;
    i += n;
  }
  std::string out = little_endian ? "\xFF\xFE" : "\xFE\xFF";
  for (char32_t cp : code_points) {
    const char lo = static_cast<char>(cp & 0xFF), hi = static_cast<char>(cp >> 8);
    out += little_endian ? std::string{lo, hi} : std::string{hi, lo};
  }
  return out;
}

const char* kShort =
    "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n1.5\n<exists>\n2\n"
    "\"TextTier\"\n\"bell\"\n0\n1.5\n1\n0.7\n\"ding\"\n"
    "\"IntervalTier\"\n\"spk1 - phones\"\n0\n1.5\n4\n"
    "0\n0.25\n\"\"\n0.25\n0.5\n\"b\"\n0.5\n1.0\n\"say \"\"u\"\"\"\n1.0\n1.5\n\"sil\"\n";

}  // namespace

TEST_CASE("TextGrid: a real MFA file in the long text form (IPA labels)") {
  const PhonemeTimeline t = dh::read_textgrid(data_dir() / "mfa_michael.TextGrid");
  CHECK(t.tier == "phones");
  REQUIRE(t.intervals.size() == 18);
  CHECK(t.intervals[0].label == "m");
  CHECK(t.intervals[0].start == 0.0);
  CHECK(t.intervals[0].end == doctest::Approx(0.11));
  CHECK(t.intervals[1].label == "ɑ");
  CHECK(t.intervals[3].label == "tʲ");
  CHECK(t.intervals[17].label == "ɚ");
  CHECK(t.intervals[17].end == doctest::Approx(1.358685));
  CHECK(t.intervals[17].line > t.intervals[0].line);
  // The words tier is there too.
  const PhonemeTimeline words = dh::read_textgrid(data_dir() / "mfa_michael.TextGrid", "words");
  REQUIRE(words.intervals.size() == 3);
  CHECK(words.intervals[2].label == "aligner");
}

TEST_CASE("TextGrid: a real MFA file in the short text form (ARPAbet labels, silences dropped)") {
  const PhonemeTimeline t = dh::read_phoneme_timeline(data_dir() / "acoustic_corpus.TextGrid");
  // 216 intervals on the phones tier, 13 of them empty (silence).
  REQUIRE(t.intervals.size() == 203);
  CHECK(t.intervals[0].label == "DH");
  CHECK(t.intervals[0].start == doctest::Approx(1.05));
  CHECK(t.intervals[10].label == "S");
  CHECK(t.intervals[10].start == doctest::Approx(1.71));
  CHECK(t.intervals.back().label == "S");
  CHECK(t.intervals.back().end == doctest::Approx(25.25));
  // The recording goes on in silence after the last phoneme, to the tier's xmax.
  CHECK(t.end == doctest::Approx(26.72325));
  CHECK(dh::timeline_end(t) == doctest::Approx(26.72325));
}

TEST_CASE("TextGrid: speaker tiers, \"\" escapes, silence labels, point tiers skipped unless chosen") {
  const PhonemeTimeline t = dh::read_textgrid(save(kShort, "short.TextGrid"));
  CHECK(t.tier == "spk1 - phones");
  REQUIRE(t.intervals.size() == 2);  // "" and "sil" are silence
  CHECK(t.intervals[0].label == "b");
  CHECK(t.intervals[0].start == 0.25);
  CHECK(t.intervals[1].label == "say \"u\"");
  CHECK(t.intervals[1].line == 26);
  check_error(kShort, "point.TextGrid", {"line 8", "\"bell\" is a point tier", "expected an interval tier"},
              "bell");
  check_error(kShort, "missing_tier.TextGrid",
              {"no interval tier named \"words\"", "\"bell\", \"spk1 - phones\""}, "words");
}

TEST_CASE("TextGrid: UTF-16 LE and BE with BOM and UTF-8 with BOM give the same intervals") {
  const std::string text = std::string(kShort).replace(std::string(kShort).find("\"b\""), 3, "\"ɑ̃\"");
  for (const std::string& bytes : {utf16(text, true), utf16(text, false), "\xEF\xBB\xBF" + text}) {
    const PhonemeTimeline t = dh::read_textgrid(save(bytes, "encoded.TextGrid"));
    REQUIRE(t.intervals.size() == 2);
    CHECK(t.intervals[0].label == "ɑ̃");
    CHECK(t.intervals[1].end == 1.0);
  }
}

TEST_CASE("TextGrid: write then read gives the same intervals (gaps become silence)") {
  PhonemeTimeline t;
  t.source = "memory";
  t.intervals = {{0.1, 0.2, "p", 0}, {0.2, 0.35, "a \"quoted\"", 0}, {0.5, 0.61, "ʁ", 0}};
  const fs::path path = save("", "written.TextGrid");
  dh::write_textgrid(path, t, "phones", 1.0);
  const PhonemeTimeline back = dh::read_textgrid(path);
  REQUIRE(back.intervals.size() == 3);
  for (int i = 0; i < 3; ++i) {
    CHECK(back.intervals[i].label == t.intervals[i].label);
    CHECK(back.intervals[i].start == t.intervals[i].start);
    CHECK(back.intervals[i].end == t.intervals[i].end);
  }
}

TEST_CASE("phoneme timelines: every format written then read gives the same intervals") {
  PhonemeTimeline t;
  t.source = "memory";
  t.intervals = {
      {0.05, 0.1234567, "p", 0}, {0.1234567, 0.2, "ɑ̃", 0}, {0.31, 0.4, "AH0", 0}, {0.4, 0.52, "ʁ", 0}};
  t.end = 0.75;  // a trailing silence, kept by every format
  for (const char* ext : {".TextGrid", ".lab", ".pho", ".csv"}) {
    CAPTURE(ext);
    const fs::path path = save("", std::string("round_trip") + ext);
    dh::write_phoneme_timeline(path, t);
    const PhonemeTimeline back = dh::read_phoneme_timeline(path);
    REQUIRE(back.intervals.size() == t.intervals.size());
    for (size_t i = 0; i < t.intervals.size(); ++i) {
      CHECK(back.intervals[i].label == t.intervals[i].label);
      CHECK(std::abs(back.intervals[i].start - t.intervals[i].start) <
            1e-9);  // .lab: 100 ns units, exact here
      CHECK(std::abs(back.intervals[i].end - t.intervals[i].end) < 1e-9);
    }
    CHECK(std::abs(dh::timeline_end(back) - 0.75) < 1e-9);
  }
  // Without a trailing silence the end is the last interval's, and no silence is written after it.
  t.end = 0;
  const fs::path csv = save("", "no_trailing.csv");
  dh::write_phoneme_timeline(csv, t);
  CHECK(dh::timeline_end(dh::read_phoneme_timeline(csv)) == 0.52);
  CHECK(dh::read_file_bytes(csv).find("sil") == std::string::npos);
}

TEST_CASE("HTK .lab, MBROLA .pho and CSV: known intervals") {
  const PhonemeTimeline lab =
      dh::read_phoneme_timeline(save("0 1000000 sil\n1000000 2500000 p\n2500000 4000000 a -12.5\n", "t.lab"));
  REQUIRE(lab.intervals.size() == 2);
  CHECK(lab.intervals[0].label == "p");
  CHECK(lab.intervals[0].start == doctest::Approx(0.1));
  CHECK(lab.intervals[1].end == doctest::Approx(0.4));
  CHECK(lab.intervals[1].line == 3);
  CHECK(dh::timeline_end(lab) == doctest::Approx(0.4));
  const PhonemeTimeline lab_pause =
      dh::read_phoneme_timeline(save("1000000 2500000 p\n2500000 9000000 sil\n", "pause.lab"));
  CHECK(dh::timeline_end(lab_pause) == doctest::Approx(0.9));

  const PhonemeTimeline pho =
      dh::read_phoneme_timeline(save("; bonjour\n_ 100\nb 60 50 120\nO~ 140 0 110 100 100\n_ 50\n", "t.pho"));
  REQUIRE(pho.intervals.size() == 2);
  CHECK(pho.intervals[0].label == "b");
  CHECK(pho.intervals[0].start == doctest::Approx(0.1));
  CHECK(pho.intervals[1].label == "O~");
  CHECK(pho.intervals[1].end == doctest::Approx(0.3));
  CHECK(dh::timeline_end(pho) == doctest::Approx(0.35));  // the closing `_ 50` pause

  const PhonemeTimeline csv =
      dh::read_phoneme_timeline(save("start,end,phoneme\n0.0,0.1,\n0.1,0.2,m\n0.2,0.4,u\n", "t.csv"));
  REQUIRE(csv.intervals.size() == 2);
  CHECK(csv.intervals[0].label == "m");
  CHECK(csv.intervals[1].start == doctest::Approx(0.2));
  const PhonemeTimeline csv_pause =
      dh::read_phoneme_timeline(save("0.1,0.2,m\n0.2,0.4,u\n0.4,1.0,sil\n", "pause.csv"));
  CHECK(dh::timeline_end(csv_pause) == doctest::Approx(1.0));
}

TEST_CASE("phoneme timelines: bad input names the file, the line and what was expected") {
  check_error("", "empty.csv", {"no phonemes"});
  check_error("0.0,0.1,a\n0.3,0.2,b\n", "negative.csv", {"line 2", "expected start < end"});
  check_error("0.0,0.3,a\n0.2,0.4,b\n", "overlap.csv", {"line 2", "non-overlapping"});
  check_error("0.5,0.6,a\n0.1,0.2,b\n", "unsorted.csv", {"line 2", "sorted"});
  check_error("0.0,x,a\n", "nan.csv", {"line 1", "expected an end time in seconds, got 'x'"});
  check_error("0.0,0.1\n", "fields.csv", {"line 1", "expected 3 fields"});
  check_error("0 100\n", "short.lab", {"line 1", "expected `start end label`"});
  check_error("a -40\n", "neg.pho", {"line 1", "positive duration"});
  check_error("a 40 50\n", "pitch.pho", {"line 1", "pairs"});
  check_error(
      "File type = \"ooTextFile\"\nObject class = "
      "\"TextGrid\"\n0\n1\n<exists>\n1\n\"IntervalTier\"\n\"phones\"\n0\n1\n2\n0\n0.5\n\"a\"\n0.5\n",
      "truncated.TextGrid", {"end of file", "expected an interval's xmax"});
  check_error("File type = \"ooTextFile\"\nObject class = \"Pitch 1\"\n", "pitch.TextGrid",
              {"line 2", "TextGrid"});
  check_error(
      "File type = \"ooTextFile\"\nObject class = "
      "\"TextGrid\"\n0\n1\n<exists>\n1\n\"IntervalTier\"\n\"phones\"\n0\n1\n2\n0\n0.6\n\"a\"\n0."
      "5\n1\n\"b\"\n",
      "overlap.TextGrid", {"line 15", "non-overlapping"});
  check_error(
      "File type = \"ooTextFile\"\nObject class = "
      "\"TextGrid\"\n0\n1\n<exists>\n1\n\"IntervalTier\"\n\"phones\"\n0\n1\n1\n0\n1\n\"a\n",
      "unclosed.TextGrid", {"line 14", "not closed"});
  check_error("x", "timeline.txt", {"unknown phoneme timeline format"});
}
