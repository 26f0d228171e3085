#include "play_app.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <chrono>
#include <cstdio>
#include <algorithm>
#include <deque>
#include <optional>

#include "audio_playback.h"
#include "common/error.h"
#include "formats/mesh_io.h"
#include "formats/wav_io.h"
#include "frame_loop.h"
#include "gpu_context.h"
#include "imgui_layer.h"
#include "play_ui.h"
#include "swapchain_target.h"
#include "vk_check.h"
#include "track_helpers.h"

namespace dh {

Antialiasing parse_antialiasing(const std::string& name) {
  if (name == "auto") return Antialiasing::automatic;
  if (name == "msaa") return Antialiasing::msaa;
  if (name == "fxaa") return Antialiasing::fxaa;
  if (name == "none") return Antialiasing::none;
  throw Error("anti-aliasing: expected auto, msaa, fxaa or none, got '" + name + "'");
}

namespace {

// One frame back or forward (← / →, the < > buttons, the script's `step`) moves the time by 1/60 s.
constexpr float kStepsPerSecond = 60.0f;

using Clock = std::chrono::steady_clock;

// GLFW's last error, for the message when the window cannot be opened.
std::string g_glfw_error;
void remember_glfw_error(int code, const char* text) { g_glfw_error = std::to_string(code) + ": " + (text ? text : ""); }

struct GlfwWindow {
  GLFWwindow* window = nullptr;
  GlfwWindow(int width, int height) {
    glfwSetErrorCallback(remember_glfw_error);
    if (!glfwInit())
      throw Error("play: cannot open a window (GLFW: " + g_glfw_error +
                  "); is there a display? Without one, run under Xvfb (xvfb-run densehead play …)");
    if (!glfwVulkanSupported()) {
      glfwTerminate();
      throw Error("play: GLFW finds no Vulkan loader for windows (Debian: libvulkan1)");
    }
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    window = glfwCreateWindow(width, height, "densehead play", nullptr, nullptr);
    if (!window) {
      glfwTerminate();
      throw Error("play: cannot create a " + std::to_string(width) + "x" + std::to_string(height) +
                  " window (GLFW: " + g_glfw_error + ")");
    }
  }
  ~GlfwWindow() {
    glfwDestroyWindow(window);
    glfwTerminate();
  }
  GlfwWindow(const GlfwWindow&) = delete;
  GlfwWindow& operator=(const GlfwWindow&) = delete;
  VkExtent2D framebuffer_extent() const {
    int w = 0, h = 0;
    glfwGetFramebufferSize(window, &w, &h);
    return {uint32_t(std::max(w, 0)), uint32_t(std::max(h, 0))};
  }
};

GpuContextOptions window_context_options(GLFWwindow* window, const PlayerOptions& options) {
  GpuContextOptions gpu;
  if (options.validate) {
    gpu.validation = true;
    gpu.require_validation = true;
  }
  if (options.quiet) gpu.log = [](const std::string&) {};
  uint32_t count = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&count);
  for (uint32_t i = 0; i < count; ++i) gpu.instance_extensions.push_back(names[i]);
  gpu.create_surface = [window](VkInstance instance) {
    VkSurfaceKHR surface = VK_NULL_HANDLE;
    const VkResult r = glfwCreateWindowSurface(instance, window, nullptr, &surface);
    if (r != VK_SUCCESS) throw_vulkan_error("glfwCreateWindowSurface", __FILE__, __LINE__, r);
    return surface;
  };
  return gpu;
}

// Frames per second over the last second of frames.
class FpsMeter {
 public:
  void frame(Clock::time_point now) {
    times_.push_back(now);
    while (times_.size() > 2 && now - times_.front() > std::chrono::seconds(1)) times_.pop_front();
  }
  double fps() const {
    if (times_.size() < 2) return 0;
    return double(times_.size() - 1) / std::chrono::duration<double>(times_.back() - times_.front()).count();
  }
  // Median interval between the frames of the last second, ms.
  double median_frame_ms() const {
    std::vector<double> intervals;
    for (size_t i = 1; i < times_.size(); ++i)
      intervals.push_back(std::chrono::duration<double, std::milli>(times_[i] - times_[i - 1]).count());
    if (intervals.empty()) return 0;
    std::nth_element(intervals.begin(), intervals.begin() + intervals.size() / 2, intervals.end());
    return intervals[intervals.size() / 2];
  }

 private:
  std::deque<Clock::time_point> times_;
};

class PlayerApp {
 public:
  PlayerApp(const DenseModel& model, PlaySession& session, const PlayerOptions& options);
  ~PlayerApp();
  int run();

 private:
  bool draw_frame();
  void recreate_target();
  void advance_time(double wall_dt);
  void follow_audio(bool seeked);
  void run_script();
  void run_command(const ScriptCommand& c);
  void say(const std::string& text);
  void report();
  void handle_mouse();

  const DenseModel& model_;
  PlaySession& session_;
  PlayerOptions options_;
  GlfwWindow window_;
  std::unique_ptr<GpuContext> context_;
  std::unique_ptr<SwapchainTarget> target_;
  std::unique_ptr<FrameLoop> loop_;
  std::unique_ptr<ImGuiLayer> imgui_;
  std::unique_ptr<AudioPlayback> audio_;
  PlayerUi ui_;
  UiStatus status_;
  FpsMeter fps_;
  Clock::time_point start_ = Clock::now(), last_frame_ = Clock::now();
  long frames_drawn_ = 0;
  size_t next_command_ = 0;
  long wait_frames_ = 0;
  std::string screenshot_path_;  // written after the frame being drawn
  bool quit_ = false;
  int exit_code_ = 0;
};

PlayerApp::PlayerApp(const DenseModel& model, PlaySession& session, const PlayerOptions& options)
    : model_(model), session_(session), options_(options), window_(options.width, options.height) {
  context_ = std::make_unique<GpuContext>(window_context_options(window_.window, options));
  const bool cpu = context_->properties().deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
  Antialiasing aa = options.antialiasing;
  if (aa == Antialiasing::automatic) aa = cpu ? Antialiasing::fxaa : Antialiasing::msaa;
  SwapchainOptions swap;
  swap.vsync = options.vsync;
  swap.samples = aa == Antialiasing::msaa ? context_->msaa_samples(options.msaa) : VK_SAMPLE_COUNT_1_BIT;
  swap.fxaa = aa == Antialiasing::fxaa;
  target_ = std::make_unique<SwapchainTarget>(*context_, window_.framebuffer_extent(), swap);
  loop_ = std::make_unique<FrameLoop>(*context_, model, *target_);
  imgui_ = std::make_unique<ImGuiLayer>(window_.window, *context_, *target_);
  status_.device = context_->device_description();
  status_.antialiasing = swap.fxaa ? "FXAA (1 sample)"
                         : swap.samples > 1 ? std::to_string(int(swap.samples)) + "x MSAA" : "none";
  status_.present_mode = target_->present_mode_name();
  status_.can_say = !options.lang.empty();
  status_.audio = "none";
  if (options.audio) {
    try {
      audio_ = std::make_unique<AudioPlayback>(*options.audio);
      status_.audio = "ready (" + audio_->driver_name() + ")";
    } catch (const Error& e) {  // no output device: the face still plays; say why there is no sound
      status_.audio = "none (no audio device)";
      if (!options.quiet) std::fprintf(stderr, "play: %s; playing without sound\n", e.what());
    }
  }
  if (!options.quiet)
    std::fprintf(stderr, "play: %s, anti-aliasing %s, %s\n", status_.device.c_str(), status_.antialiasing.c_str(),
                 status_.present_mode.c_str());
}

PlayerApp::~PlayerApp() {
  if (loop_) loop_->wait_idle();
}

void PlayerApp::recreate_target() {
  VkExtent2D extent = window_.framebuffer_extent();
  target_->recreate(extent);
}

// Without audio, or with audio muted at speeds other than 1×, wall time × speed; with audio at 1×, the
// audio clock (what is heard) is the time.
void PlayerApp::advance_time(double wall_dt) {
  PlaybackClock* clock = session_.clock();
  if (!clock || session_.manual()) return;
  ClockStep step = ClockStep::continued;
  if (audio_ && clock->audio_drives_time() && !audio_->paused()) step = clock->sync_to_audio(audio_->clock_seconds());
  else step = clock->advance(wall_dt);
  if (step != ClockStep::continued) follow_audio(true);
}

// Keeps the audio where the clock is: playing from the clock's time at 1×, paused otherwise.
void PlayerApp::follow_audio(bool seeked) {
  if (!audio_) return;
  PlaybackClock* clock = session_.clock();
  const bool should_play = clock && clock->audio_drives_time() && !session_.manual();
  if (!should_play) {
    if (!audio_->paused()) audio_->pause();
    status_.audio = clock && clock->playing() && clock->speed() != 1.0 ? "muted at speeds other than 1x" : "paused";
    return;
  }
  if (seeked || audio_->paused()) audio_->play_from(clock->time());
  audio_->pump();
  status_.audio = "playing (" + audio_->driver_name() + ")";
}

void PlayerApp::handle_mouse() {
  const ImGuiIO& io = ImGui::GetIO();
  if (imgui_->wants_mouse()) return;
  const bool dragging = ImGui::IsMouseDown(ImGuiMouseButton_Left);
  PlayerUi::orbit(session_.view, dragging ? io.MouseDelta.x : 0.0f, dragging ? io.MouseDelta.y : 0.0f, io.MouseWheel);
}

bool PlayerApp::draw_frame() {
  imgui_->new_frame();
  const UiRequests requests = session_.view.ui ? ui_.draw(session_, status_, kStepsPerSecond) : UiRequests{};
  handle_mouse();
  if (!requests.say.empty()) {
    try {
      say(requests.say);
    } catch (const Error&) {  // shown in the Playback panel (status_.message); the player goes on
    }
  }
  follow_audio(requests.seeked);

  std::vector<float> alpha = session_.alpha();
  std::vector<float> compared = session_.compare_alpha();
  if (session_.view.show_compared && !compared.empty()) std::swap(alpha, compared);
  const VkExtent2D extent = target_->extent();
  const Camera camera = session_.camera(float(extent.width) / float(std::max(1u, extent.height)));
  FrameInput input;
  input.alpha = alpha;
  input.camera = &camera;
  input.wireframe = session_.view.wireframe;
  input.markers = session_.view.markers;
  input.textured = session_.view.texture;
  if (session_.view.heat_map) input.compare_alpha = compared;  // empty without a compared track
  input.heat_full_scale_mm = session_.view.heat_full_scale_mm;
  input.overlay_pass = [&](VkCommandBuffer cmd) { imgui_->record(cmd, *target_); };
  if (!screenshot_path_.empty()) target_->request_screenshot();
  const std::optional<int> slot = loop_->submit(*target_, input);
  if (!slot) {
    ImGui::EndFrame();  // nothing drawn: the swapchain is out of date
    return false;
  }
  if (!screenshot_path_.empty()) {
    loop_->wait(*slot);
    write_png(screenshot_path_, target_->read_screenshot());
    if (!options_.quiet) std::fprintf(stderr, "play: wrote %s\n", screenshot_path_.c_str());
    screenshot_path_.clear();
  }
  return true;
}

int PlayerApp::run() {
  if (!options_.initial_text.empty()) say(options_.initial_text);
  while (!quit_ && !glfwWindowShouldClose(window_.window)) {
    glfwPollEvents();
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - last_frame_).count();
    last_frame_ = now;
    advance_time(dt);
    run_script();
    if (quit_) break;
    const VkExtent2D extent = window_.framebuffer_extent();
    if (extent.width == 0 || extent.height == 0) {  // minimised: nothing to draw into
      glfwWaitEventsTimeout(0.05);
      if (wait_frames_ > 0) --wait_frames_;  // a script still moves on
      continue;
    }
    if (!target_->usable() || target_->out_of_date() || extent.width != target_->extent().width ||
        extent.height != target_->extent().height)
      recreate_target();
    if (!draw_frame()) continue;
    ++frames_drawn_;
    fps_.frame(Clock::now());
    status_.fps = fps_.fps();
    if (wait_frames_ > 0) --wait_frames_;
  }
  loop_->wait_idle();
  return exit_code_;
}

void PlayerApp::run_script() {
  while (!quit_ && wait_frames_ == 0 && screenshot_path_.empty() && next_command_ < options_.script.size()) {
    const ScriptCommand& c = options_.script[next_command_++];
    try {
      run_command(c);
    } catch (const Error& e) {
      // As every other user error (main.cpp), so that a script run by hand and one run by a test read alike.
      std::fprintf(stderr, "densehead: error: %s: at line %d: %s\n", options_.script_source.c_str(), c.line,
                   e.what());
      exit_code_ = 1;
      quit_ = true;
    }
  }
}

// One script command (play_script.h); errors name what was wrong, the caller adds the line.
void PlayerApp::run_command(const ScriptCommand& c) {
  PlaybackClock* clock = session_.clock();
  auto need_clock = [&]() -> PlaybackClock& {
    if (!clock) throw Error(c.name + " needs a track (give --track, --phonemes or --text)");
    return *clock;
  };
  const auto& n = c.numbers;
  if (c.name == "wait") wait_frames_ = long(n[0]);
  else if (c.name == "set") session_.set_mode(session_.mode_index(c.args[0]), n[0]);
  else if (c.name == "viseme") session_.set_viseme(c.args[0]);
  else if (c.name == "reset") session_.reset_pose();
  else if (c.name == "play") { session_.follow_track(); need_clock().play(); follow_audio(true); }
  else if (c.name == "pause") { need_clock().pause(); follow_audio(false); }
  else if (c.name == "seek") { session_.follow_track(); need_clock().seek(n[0]); follow_audio(true);
  } else if (c.name == "speed") {
    need_clock().set_speed(n[0]);
    follow_audio(true);
  } else if (c.name == "step") {  // as the ← / → keys and the < > buttons
    session_.follow_track();
    need_clock().step(int(n[0]), kStepsPerSecond);
    follow_audio(true);
  } else if (c.name == "heatscale")
    session_.view.heat_full_scale_mm = float(n[0]);
  else if (c.name == "loop") {
    if (c.args[0] == "off") need_clock().clear_loop();
    else need_clock().loop(n[0], n[1]);
  } else if (c.name == "camera") {
    session_.view.preset = parse_camera_view(c.args[0]);
    session_.view.yaw_deg = session_.view.pitch_deg = 0;
    session_.view.zoom = 1;
  } else if (c.name == "orbit") {
    session_.view.yaw_deg = float(n[0]);
    session_.view.pitch_deg = float(n[1]);
    session_.view.zoom = float(n[2]);
  } else if (c.name == "toggle") {
    ViewState& v = session_.view;
    bool& flag = c.args[0] == "texture"     ? v.texture
                 : c.args[0] == "wireframe" ? v.wireframe
                 : c.args[0] == "markers"   ? v.markers
                 : c.args[0] == "heatmap"   ? v.heat_map
                                            : v.ui;
    flag = c.args[1] == "on";
  } else if (c.name == "resize") glfwSetWindowSize(window_.window, int(n[0]), int(n[1]));
  else if (c.name == "minimize") glfwIconifyWindow(window_.window);
  else if (c.name == "restore") glfwRestoreWindow(window_.window);
  else if (c.name == "say") say(c.args[0]);
  else if (c.name == "report") report();
  else if (c.name == "screenshot") screenshot_path_ = c.args[0];
  else if (c.name == "quit") quit_ = true;
}

void PlayerApp::say(const std::string& text) {
  if (options_.lang.empty()) throw Error("say: the player was started without --lang");
  try {
    SpeechOptions speech;
    speech.voice = options_.lang;
    SpokenTrack spoken = spoken_track(model_, "the model", text, speech, options_.lang, 120.0);
    session_.set_track(std::move(spoken.result.track), "say");
    audio_.reset();
    try {
      WavAudio wav;
      wav.sample_rate = spoken.speech.sample_rate;
      wav.data = pcm16_bytes(spoken.speech.samples);
      audio_ = std::make_unique<AudioPlayback>(std::move(wav));
    } catch (const Error& e) {
      status_.audio = "none (no audio device)";
      if (!options_.quiet) std::fprintf(stderr, "play: %s; saying it without sound\n", e.what());
    }
    session_.clock()->play();
    follow_audio(true);
    status_.message = "saying: " + text;
  } catch (const Error& e) {
    status_.message = e.what();
    throw;
  }
}

void PlayerApp::report() {
  const PlaybackClock* clock = session_.clock();
  const double wall = std::chrono::duration<double>(Clock::now() - start_).count();
  const VkExtent2D e = target_->extent();
  std::printf(
      "report frame=%ld wall=%.6f time=%.6f speed=%.3f playing=%d phoneme=%s fps=%.2f frame_ms=%.3f "
      "size=%ux%u "
      "audio=%s diff_mm=%.6f heat_mm=%.2f\n",
      frames_drawn_, wall, clock ? clock->time() : 0.0, clock ? clock->speed() : 1.0,
      clock && clock->playing() ? 1 : 0,
      session_.current_phoneme().empty() ? "-" : session_.current_phoneme().c_str(), status_.fps,
      fps_.median_frame_ms(), e.width, e.height,
      audio_ ? std::to_string(audio_->clock_seconds()).c_str() : "-", session_.current_difference_mm(),
      session_.view.heat_full_scale_mm);
  std::fflush(stdout);
}

}  // namespace

int run_player(const DenseModel& model, PlaySession& session, const PlayerOptions& options) {
  int code = 0;
  {
    PlayerApp app(model, session, options);
    code = app.run();
  }  // every Vulkan object destroyed: the layer reports leaks at vkDestroyDevice
  const ValidationCounts counts = validation_totals();
  if (counts.errors + counts.warnings > 0) {
    std::fprintf(stderr, "play: Vulkan validation reported %d error(s) and %d warning(s) (see above)\n", counts.errors,
                 counts.warnings);
    return 1;
  }
  return code;
}

}  // namespace dh
