// The player's panels (Dear ImGui), drawn every frame over the face:
//   Modes     one slider per mode over ±3σ_k (name and explained variance), reset, one button per viseme
//   Playback  play/pause, frame steps, speed 0.1×–2×, the timeline (scrub), A–B loop marks, the phoneme strip
//             under it with the current phoneme lit, a sentence field (Enter: the head says it)
//   Compare   (with a compared track) heat map on/off and its scale with a colour legend in mm, which pose
//             is shaped, the current difference, and the phonemes sorted by how far the two differ there
//             (a row: seek to it and loop it)
//   View      camera presets (front, three-quarter, profile, mouth close-up), orbit reset, texture /
//             wireframe / markers, frames per second, device, anti-aliasing, present mode
// Mouse: drag on the face orbits, the wheel zooms. Keys: space play/pause, ←/→ one frame, Home to 0.
#pragma once

#include <string>

#include "play_session.h"

namespace dh {

// What the panels show about the renderer and what they ask of the player.
struct UiStatus {
  double fps = 0;             // frames per second, averaged over the last second
  std::string device;         // the Vulkan device
  std::string antialiasing;   // e.g. "4x MSAA", "FXAA (1 sample)"
  std::string present_mode;   // e.g. VK_PRESENT_MODE_FIFO_KHR
  std::string audio;          // "playing", "muted at 0.5x", "none: <why>"
  bool can_say = false;       // a language for `say` is known
  std::string message;        // the last error or notice, shown in the Playback panel
};

struct UiRequests {
  std::string say;  // a sentence to speak (non-empty when Enter was pressed in the field)
  bool seeked = false;  // the time jumped (scrub, step, seek): the audio must follow
};

class PlayerUi {
 public:
  UiRequests draw(PlaySession& session, const UiStatus& status, float fps_for_steps);
  // Mouse orbit and zoom on the face (call when ImGui does not want the mouse).
  static void orbit(ViewState& view, float dx_pixels, float dy_pixels, float wheel);

 private:
  void draw_modes(PlaySession& session);
  UiRequests draw_playback(PlaySession& session, const UiStatus& status, float fps_for_steps);
  void draw_view(PlaySession& session, const UiStatus& status);
  bool draw_compare(PlaySession& session);  // true: it seeked
  void draw_phoneme_strip(const PlaySession& session);
  void handle_keys(PlaySession& session, float fps_for_steps, UiRequests& requests);
  // The next window at (x, y), `width` wide: where it starts, and again whenever the window's size changes
  // (the panels keep to the edges they belong to); between, where the user dragged it. A side panel starts
  // folded in a window under 1000 pixels wide, so that it leaves the face in view.
  void place_next_window(float x, float y, float width, bool side_panel = false) const;

  float laid_out_width_ = 0, laid_out_height_ = 0;  // the display size the panels were placed for
  bool relayout_ = true;
  char sentence_[512] = {};
  double mark_a_ = -1, mark_b_ = -1;  // A–B marks set by the buttons (s), −1: not set
};

}  // namespace dh
