// Our TextGrid reader against Praat itself (Debian `praat`, `praat_nogui --run`): for the real MFA files
// (long and short text forms), Praat's own list of the phones tier's intervals (tests/formats/praat/
// intervals.praat) equals ours, and so do the TextGrids Praat writes back in both text forms (UTF-16 BE
// with BOM, as Praat writes files with non-ASCII labels).
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "common/external_tool.h"
#include "formats/phoneme_io.h"
#include "formats/text_fields.h"

namespace fs = std::filesystem;

namespace {

// Praat's intervals (start, end, label), silences dropped as our reader drops them.
std::vector<dh::PhonemeInterval> praat_intervals(const fs::path& listing) {
  std::vector<dh::PhonemeInterval> out;
  const std::string text = dh::text::to_utf8(dh::read_file_bytes(listing), listing.string());
  for (const dh::text::Line& line : dh::text::split_lines(text)) {
    const std::vector<std::string_view> f = dh::text::split_fields(line.text, '\t');
    if (f.size() != 3) continue;
    dh::PhonemeInterval iv;
    REQUIRE(dh::text::parse_number(f[0], iv.start));
    REQUIRE(dh::text::parse_number(f[1], iv.end));
    iv.label = dh::normalise_silence(std::string(f[2]));
    if (!iv.label.empty()) out.push_back(iv);
  }
  return out;
}

void check_same(const std::vector<dh::PhonemeInterval>& ours, const std::vector<dh::PhonemeInterval>& praat) {
  REQUIRE(ours.size() == praat.size());
  for (size_t i = 0; i < ours.size(); ++i) {
    CAPTURE(i);
    CHECK(ours[i].label == praat[i].label);
    CHECK(std::abs(ours[i].start - praat[i].start) < 1e-9);
    CHECK(std::abs(ours[i].end - praat[i].end) < 1e-9);
  }
}

}  // namespace

TEST_CASE("TextGrid: our reader gives Praat's intervals for the MFA files and for what Praat writes") {
  dh::test::require_command("praat_nogui", "praat");
  const fs::path dir = fs::absolute(fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "praat");
  fs::create_directories(dir);
  const fs::path script = fs::path(DENSEHEAD_SOURCE_DIR) / "tests/formats/praat/intervals.praat";
  for (const char* name : {"mfa_michael", "acoustic_corpus"}) {
    CAPTURE(name);
    const fs::path input =
        fs::path(DENSEHEAD_SOURCE_DIR) / "tests/data/mfa-english" / (std::string(name) + ".TextGrid");
    const fs::path listing = dir / (std::string(name) + ".txt"),
                   long_form = dir / (std::string(name) + ".long.TextGrid"),
                   short_form = dir / (std::string(name) + ".short.TextGrid");
    for (const fs::path& p : {listing, long_form, short_form}) fs::remove(p);
    const std::string command = "praat_nogui --run '" + script.string() + "' '" + input.string() +
                                "' phones '" + listing.string() + "' '" + long_form.string() + "' '" +
                                short_form.string() + "'";
    REQUIRE(std::system(command.c_str()) == 0);
    const std::vector<dh::PhonemeInterval> praat = praat_intervals(listing);
    CHECK(praat.size() > 15);
    check_same(dh::read_textgrid(input).intervals, praat);
    const std::string written = dh::read_file_bytes(short_form);
    // Praat writes UTF-16 BE when a label is not ASCII (the IPA file), else ASCII.
    CHECK((written.substr(0, 2) == "\xFE\xFF") == (std::string(name) == "mfa_michael"));
    check_same(dh::read_textgrid(long_form).intervals, praat);
    check_same(dh::read_textgrid(short_form).intervals, praat);
  }
}
