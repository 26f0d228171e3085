// PlayerApp: the `densehead play` window. It owns the GLFW window and everything drawn into it: the GPU
// context made with the window's surface, the SwapchainTarget, the engine's FrameLoop (the same one the
// batch renderer uses), the ImGui layer drawn as the loop's overlay pass, the panels, the script runner and
// the audio. The state it shows is a PlaySession.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/dense_model.h"
#include "formats/wav_io.h"
#include "play_script.h"
#include "play_session.h"

namespace dh {

enum class Antialiasing { automatic, msaa, fxaa, none };
Antialiasing parse_antialiasing(const std::string& name);  // auto | msaa | fxaa | none

struct PlayerOptions {
  int width = 1280, height = 720;  // window size, pixels
  bool vsync = true;
  Antialiasing antialiasing = Antialiasing::automatic;  // automatic: FXAA on a CPU device, else MSAA
  int msaa = 4;                    // samples wanted with MSAA
  bool validate = false;           // Vulkan validation layer on; any message fails the run (exit 1)
  bool quiet = false;              // no device line or notices on stderr
  std::string lang;                // language of `say` (fr, en); empty: no sentence field
  std::optional<WavAudio> audio;   // played in sync with the track; none: silent
  std::string initial_text;        // a sentence said when the window opens (needs lang)
  std::vector<ScriptCommand> script;
  std::string script_source;       // the script's file, for messages
};

// Opens the window and plays until the window is closed or the script says quit. Returns the exit code:
// 0, or 1 when the validation layer reported anything or a script command failed (message on stderr).
// Throws dh::Error when no window or no Vulkan device can be had.
int run_player(const DenseModel& model, PlaySession& session, const PlayerOptions& options);

}  // namespace dh
