// Player scripts: `densehead play --script FILE` runs one command per line, for tests and for recording
// demos without a hand on the mouse. Blank lines and `#` comments are skipped.
//
//   wait N              let N frames be drawn (N ≥ 1)
//   set MODE S          mode MODE (a name, e.g. mode1) at S standard deviations, as the sliders show
//   viseme LABEL        the model's viseme (e.g. u, m, a)
//   reset               the mean face
//   play | pause        the track's transport
//   seek T              to T seconds
//   speed X             0.1 … 2
//   loop A B            A–B loop (seconds); `loop off` clears it
//   camera NAME         front, three-quarter, profile or mouth
//   orbit YAW PITCH ZOOM  on top of the preset (degrees, degrees, factor)
//   toggle NAME on|off  texture, wireframe, markers, heatmap or ui (the panels)
//   resize W H          the window's size in pixels
//   minimize | restore  iconify the window and bring it back
//   say TEXT            speak TEXT (espeak-ng) with the language given to the player
//   report              print one line: frame, wall seconds, track time, speed, playing, phoneme, fps,
//                       window size, audio clock, current difference to the compared track (mm)
//   screenshot FILE     write what the window shows to FILE (PNG), after the frame is drawn
//   quit                exit 0
//
// parse_script checks every line before anything runs: an unknown command or a bad argument is an error
// naming the file and the line.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace dh {

struct ScriptCommand {
  std::string name;               // as above
  std::vector<std::string> args;  // the rest of the line, split on blanks (`say`: one argument, the text)
  std::vector<double> numbers;    // the numeric arguments, parsed (wait, set, seek, speed, loop, orbit, resize)
  int line = 0;                   // 1-based line in the file
};

std::vector<ScriptCommand> parse_script(const std::string& text, const std::string& source);
std::vector<ScriptCommand> read_script(const std::filesystem::path& path);

}  // namespace dh
