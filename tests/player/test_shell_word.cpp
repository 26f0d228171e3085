// The commands the program prints and hands to the shell: each word read back by a real shell as it was.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "common/run_command.h"
#include "shell_word.h"

TEST_CASE("shell_word: /bin/sh reads every word back as it was") {
  const std::vector<std::string> words = {"plain-word_1.csv", "Bonjour, je suis une tête parlante.",
                                          "it's", "$HOME", "a\"b", "back\\slash", "semi;colon", "*", ""};
  for (const std::string& w : words) {
    CAPTURE(w);
    const std::string quoted = dh::shell_word(w);
    // printf %s prints its argument exactly; the brackets show where the word starts and ends.
    const dh::test::CommandResult r = dh::test::run_command("printf '[%s]' " + quoted);
    CHECK(r.exit_code == 0);
    CHECK(r.output == "[" + w + "]");
  }
  CHECK(dh::shell_word("out/demo/say.csv") == "out/demo/say.csv");  // nothing to quote: shown as typed
}
