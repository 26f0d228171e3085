// densehead play as a user meets it, in a real window: a private Xvfb, the swapchain on lavapipe, Dear
// ImGui, the Vulkan validation layer on (--validate: any message, leaks at vkDestroyDevice included, makes
// the run exit 1). Each case drives the player with a script and checks its screenshots and report lines
// against what the model and the tracks say must be seen.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "camera.h"
#include "common/run_command.h"
#include "engine/engine_test_support.h"
#include "formats/dense_model_io.h"
#include "formats/mesh_io.h"
#include "formats/phoneme_io.h"
#include "formats/wav_io.h"
#include "track/track_csv.h"
#include "xvfb_display.h"

namespace {

namespace fs = std::filesystem;
using dh::Image;

fs::path case_dir(const std::string& name) {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "play" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

// The player on `model` with `script` (and any further arguments), in a fresh Xvfb.
dh::test::CommandResult play(const fs::path& dir, const std::string& script, const std::string& arguments = "") {
  write_text(dir / "script.txt", script);
  const dh::test::XvfbDisplay x;
  return dh::test::run_command(x.environment() + DENSEHEAD_BINARY + " play --validate --model " +
                               (dir / "model.glb").string() + " --script " + (dir / "script.txt").string() + " " +
                               arguments);
}

// key=value pairs of every `report` line, in order.
std::vector<std::map<std::string, std::string>> reports(const std::string& output) {
  std::vector<std::map<std::string, std::string>> out;
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("report ", 0) != 0) continue;
    std::istringstream words(line.substr(7));
    auto& fields = out.emplace_back();
    for (std::string w; words >> w;)
      if (const auto eq = w.find('='); eq != std::string::npos) fields[w.substr(0, eq)] = w.substr(eq + 1);
  }
  return out;
}
double number(const std::map<std::string, std::string>& report, const std::string& key) {
  return std::stod(report.at(key));
}

// A track of the test face's modes: mode `k` swings ±1.5σ at 1 Hz, 4 s at 120 frames/s, the others rest.
dh::Track swing_track(int k, double delay_s = 0) {
  dh::Track t;
  const int frames = 481;
  t.times.resize(frames);
  t.coefficients = dh::TrackMatrix::Zero(frames, 3);
  t.mode_names = {"jaw", "smile", "pucker"};
  for (int i = 0; i < frames; ++i) {
    t.times[i] = i / 120.0;
    t.coefficients(i, k) = float(1.5 * std::sin(2 * M_PI * (t.times[i] - delay_s)));
  }
  t.rate_hz = 120;
  return t;
}

// The screen box of the model's vertices that move more than `mm` under α, as the player frames the front
// view of a window of this size (frame_camera of the mean, as PlaySession::camera).
struct PixelBox {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  bool contains(double x, double y, double pad) const {
    return x >= x0 - pad && x <= x1 + pad && y >= y0 - pad && y <= y1 + pad;
  }
};
PixelBox moving_box(const dh::DenseModel& m, const std::vector<float>& alpha, double mm, int width, int height) {
  std::vector<float> mean(m.mean.positions.data(), m.mean.positions.data() + m.mean.positions.size());
  std::vector<float> mean_xyz;
  for (int v = 0; v < m.vertex_count(); ++v)
    for (int c = 0; c < 3; ++c) mean_xyz.push_back(m.mean.positions(v, c));
  const dh::Camera cam = dh::frame_camera(mean_xyz, float(width) / float(height));
  PixelBox box;
  for (int v = 0; v < m.vertex_count(); ++v) {
    glm::vec3 d(0.0f);
    for (int k = 0; k < m.mode_count(); ++k)
      d += alpha[size_t(k)] * glm::vec3(m.position_modes(3 * v, k), m.position_modes(3 * v + 1, k),
                                         m.position_modes(3 * v + 2, k));
    if (glm::length(d) < mm) continue;
    for (const glm::vec3 p : {glm::vec3(m.mean.positions(v, 0), m.mean.positions(v, 1), m.mean.positions(v, 2)),
                              glm::vec3(m.mean.positions(v, 0), m.mean.positions(v, 1), m.mean.positions(v, 2)) + d}) {
      const glm::vec4 clip = cam.proj * cam.view * glm::vec4(p, 1.0f);
      const double x = (clip.x / clip.w * 0.5 + 0.5) * width, y = (clip.y / clip.w * 0.5 + 0.5) * height;
      box.x0 = std::min(box.x0, x), box.x1 = std::max(box.x1, x);
      box.y0 = std::min(box.y0, y), box.y1 = std::max(box.y1, y);
    }
  }
  return box;
}

int channel_difference(const Image& a, const Image& b, size_t pixel) {
  int d = 0;
  for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(a.pixels[pixel * 3 + c]) - int(b.pixels[pixel * 3 + c])));
  return d;
}

}  // namespace

TEST_CASE("play: screenshots show the face, and a mode changes the picture only where that mode moves the face") {
  const fs::path dir = case_dir("mode_slider");
  const dh::DenseModel model = dh::test::make_test_face();
  dh::write_dense_model_glb(dir / "model.glb", model);
  const auto run = play(dir,
                        "toggle ui off\nwait 2\nscreenshot " + (dir / "a.png").string() +
                            "\nset jaw 2.0\nwait 2\nscreenshot " + (dir / "b.png").string() + "\nquit\n",
                        "--width 640 --height 480");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const Image a = dh::read_image(dir / "a.png"), b = dh::read_image(dir / "b.png");
  REQUIRE(a.width == 640);
  REQUIRE(a.height == 480);
  REQUIRE(b.width == 640);
  // The face covers a good part of the window (not a blank or background-only picture).
  const uint8_t* background = &a.pixels[0];  // the top-left corner shows the window's background
  size_t face = 0;
  for (size_t i = 0; i < size_t(a.width) * a.height; ++i)
    if (std::abs(int(a.pixels[3 * i]) - int(background[0])) + std::abs(int(a.pixels[3 * i + 1]) - int(background[1])) > 30)
      ++face;
  CHECK(face > size_t(0.15 * a.width * a.height));
  // The jaw mode at +2σ: pixels change, and only inside the screen box of the vertices it moves.
  const PixelBox box = moving_box(model, {2.0f, 0.0f, 0.0f}, 0.25, a.width, a.height);
  size_t changed = 0, outside = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (channel_difference(a, b, size_t(y) * a.width + x) <= 12) continue;
      ++changed;
      if (!box.contains(x + 0.5, y + 0.5, 4.0)) ++outside;
    }
  INFO("changed " << changed << ", outside the moving region " << outside << " (box x " << box.x0 << ".." << box.x1
                  << ", y " << box.y0 << ".." << box.y1 << ")");
  CHECK(changed > 500);
  CHECK(outside == 0);
}

TEST_CASE("play: time runs at the set speed, an A-B loop wraps, and the window survives a resize and a minimise") {
  const fs::path dir = case_dir("transport");
  dh::write_dense_model_glb(dir / "model.glb", dh::test::make_test_face(24, 30));
  dh::write_track_csv(dir / "track.csv", swing_track(0));
  std::string script = "play\nspeed 0.5\nwait 2\nreport\nwait 20\nreport\n";        // reports 0, 1: speed
  script += "speed 2\nloop 0.5 0.8\nseek 0.5\n";
  for (int i = 0; i < 6; ++i) script += "wait 3\nreport\n";                          // reports 2..7: the loop
  script += "loop off\nspeed 1\nresize 500 360\nwait 4\nreport\n";                    // report 8: resized
  script += "screenshot " + (dir / "resized.png").string() + "\n";
  script += "minimize\nwait 3\nrestore\nwait 3\nreport\nquit\n";                      // report 9: still drawing
  const auto run = play(dir, script, "--width 640 --height 480 --track " + (dir / "track.csv").string());
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const auto r = reports(run.output);
  REQUIRE(r.size() == 10);
  const double track_seconds = number(r[1], "time") - number(r[0], "time");
  const double wall_seconds = number(r[1], "wall") - number(r[0], "wall");
  INFO("track " << track_seconds << " s over wall " << wall_seconds << " s");
  CHECK(wall_seconds > 0.2);
  CHECK(track_seconds / wall_seconds == doctest::Approx(0.5).epsilon(0.02));
  bool wrapped = false;
  for (int i = 2; i < 8; ++i) {
    CHECK(number(r[size_t(i)], "time") >= 0.5 - 1e-9);
    CHECK(number(r[size_t(i)], "time") < 0.8);
    if (i > 2 && number(r[size_t(i)], "time") < number(r[size_t(i - 1)], "time")) wrapped = true;
  }
  CHECK(wrapped);
  CHECK(r[8].at("size") == "500x360");
  const Image resized = dh::read_image(dir / "resized.png");
  CHECK(resized.width == 500);
  CHECK(resized.height == 360);
  CHECK(number(r[9], "frame") > number(r[8], "frame"));  // frames drawn after minimise and restore
}

TEST_CASE("play --compare: a track against itself differs by nothing, a delayed one most at the lips") {
  const fs::path dir = case_dir("compare");
  const dh::DenseModel model = dh::test::make_test_face();
  dh::write_dense_model_glb(dir / "model.glb", model);
  dh::write_track_csv(dir / "reference.csv", swing_track(2));           // mode 2 "pucker": the lips
  dh::write_track_csv(dir / "delayed.csv", swing_track(2, 0.25));       // a quarter period late
  const std::string model_track = "--width 640 --height 480 --track " + (dir / "reference.csv").string();
  // Frame steps from the script as from the arrow keys: 1/60 s each, forward and back.
  const auto same = play(dir, "seek 0.5\nstep 6\nwait 2\nreport\nstep -12\nwait 1\nreport\nquit\n",
                         model_track + " --compare " + (dir / "reference.csv").string());
  INFO(same.output);
  REQUIRE(same.exit_code == 0);
  const auto r_same = reports(same.output);
  REQUIRE(r_same.size() == 2);
  CHECK(number(r_same[0], "diff_mm") == doctest::Approx(0.0).epsilon(1e-9));
  CHECK(number(r_same[0], "time") == doctest::Approx(0.6).epsilon(1e-6));
  CHECK(number(r_same[1], "time") == doctest::Approx(0.4).epsilon(1e-6));

  // At t = 0.25 s the reference is at +1.5σ and the delayed track at rest: they differ by the pucker alone.
  const auto delayed = play(dir,
                            "toggle ui off\nheatscale 5\nseek 0.25\nwait 2\nreport\nscreenshot " +
                                (dir / "heat.png").string() + "\nquit\n",
                            model_track + " --compare " + (dir / "delayed.csv").string());
  INFO(delayed.output);
  REQUIRE(delayed.exit_code == 0);
  const auto r = reports(delayed.output);
  REQUIRE(r.size() == 1);
  double pucker_max = 0;
  for (int v = 0; v < model.vertex_count(); ++v) pucker_max = std::max(pucker_max, 1.5 * std::abs(double(model.position_modes(3 * v + 2, 2))));
  CHECK(number(r[0], "diff_mm") == doctest::Approx(pucker_max).epsilon(0.01));
  CHECK(number(r[0], "heat_mm") == 5.0);  // the script's scale over the comparison's own
  // The hottest pixels (yellow to red: above ~60 % of the 5 mm full scale) sit on the lips, inside the screen
  // box of the vertices the pucker moves by more than half the full scale.
  const Image heat = dh::read_image(dir / "heat.png");
  const PixelBox lips = moving_box(model, {0.0f, 0.0f, 1.5f}, 2.5, heat.width, heat.height);
  size_t hot = 0, hot_on_lips = 0;
  for (int y = 0; y < heat.height; ++y)
    for (int x = 0; x < heat.width; ++x) {
      const uint8_t* p = &heat.pixels[(size_t(y) * heat.width + x) * 3];
      if (!(p[0] > 150 && p[2] < 60)) continue;  // yellow to red on the ramp
      ++hot;
      if (lips.contains(x + 0.5, y + 0.5, 6.0)) ++hot_on_lips;
    }
  INFO("hot pixels " << hot << ", on the lips " << hot_on_lips);
  CHECK(hot > 50);
  CHECK(hot_on_lips == hot);
}

TEST_CASE("play: a bad script line or audio file is an error naming the file, before any window opens") {
  const fs::path dir = case_dir("bad_script");
  dh::write_dense_model_glb(dir / "model.glb", dh::test::make_test_face(24, 30));
  // No DISPLAY: the arguments, the script and the audio are read and checked first, so a message is theirs,
  // not the window's.
  auto without_window = [&](const std::string& arguments) {
    const auto run =
        dh::test::run_command(std::string("env -u DISPLAY ") + DENSEHEAD_BINARY + " play " + arguments);
    INFO(arguments << ": " << run.output);
    CHECK(run.exit_code == 1);
    CHECK(run.output.find("cannot open a window") == std::string::npos);
    return run.output;
  };
  const std::string model = " --model " + (dir / "model.glb").string(),
                    script = " --script " + (dir / "script.txt").string();
  write_text(dir / "script.txt", "wait 2\n# a comment\nset jaw\nquit\n");
  const std::string bad_line = without_window(model + script);
  CHECK(bad_line.find("script.txt: at line 3") != std::string::npos);
  CHECK(bad_line.find("set takes 2") != std::string::npos);
  // A WAV that is not one: the reader's message (file, byte, what was expected).
  write_text(dir / "script.txt", "quit\n");
  write_text(dir / "noise.wav", "RIFF....WAVEjunk");
  CHECK(without_window(model + script + " --audio " + (dir / "noise.wav").string()).find("noise.wav") !=
        std::string::npos);
  // The WAV beside a track with its name is the track's own (as `say` writes UTT.csv and UTT.wav): read, and
  // here refused, without --audio.
  dh::write_track_csv(dir / "utt.csv", swing_track(0));
  fs::copy_file(dir / "noise.wav", dir / "utt.wav");
  CHECK(without_window(model + script + " --track " + (dir / "utt.csv").string()).find("utt.wav") !=
        std::string::npos);
  // The same beside a timeline (UTT.TextGrid, as `say` writes it), on a model with the French table's
  // visemes.
  dh::DenseModel with_visemes = dh::test::make_test_face(24, 30);
  for (const char* label : {"a", "e", "E", "i", "o", "O", "u", "y", "2", "9", "f", "s", "S", "m", "neutral"})
    with_visemes.visemes.push_back({label, Eigen::Vector3d(0.5, 0.2, 0.0)});
  dh::write_dense_model_glb(dir / "visemes.glb", with_visemes);
  dh::PhonemeTimeline timeline;
  timeline.intervals = {{0.1, 0.3, "a", 0}};
  dh::write_phoneme_timeline(dir / "utt.TextGrid", timeline);
  CHECK(without_window(" --model " + (dir / "visemes.glb").string() + script + " --phonemes " +
                       (dir / "utt.TextGrid").string())
            .find("utt.wav") != std::string::npos);
  // A comparison needs the track it compares with.
  CHECK(without_window(model + " --compare " + (dir / "utt.csv").string())
            .find("--compare needs the track it is compared with") != std::string::npos);
}

TEST_CASE("play --aa fxaa: the picture differs from one sample only along edges, and the run says FXAA") {
  const fs::path dir = case_dir("fxaa");
  dh::write_dense_model_glb(dir / "model.glb", dh::test::make_test_face());
  const std::string script = "toggle ui off\norbit 25 10 1\nwait 2\nscreenshot " + (dir / "shot.png").string() + "\nquit\n";
  const auto plain = play(dir, script, "--width 480 --height 360 --aa none");
  REQUIRE(plain.exit_code == 0);
  fs::rename(dir / "shot.png", dir / "plain.png");
  const auto fxaa = play(dir, script, "--width 480 --height 360 --aa fxaa");
  INFO(fxaa.output);
  REQUIRE(fxaa.exit_code == 0);
  CHECK(fxaa.output.find("anti-aliasing FXAA") != std::string::npos);
  const Image a = dh::read_image(dir / "plain.png"), b = dh::read_image(dir / "shot.png");
  REQUIRE(a.width == b.width);
  // An edge pixel of the one-sample picture: some neighbour differs from it by more than 24 levels.
  auto on_edge = [&](int x, int y) {
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        const int u = std::clamp(x + dx, 0, a.width - 1), v = std::clamp(y + dy, 0, a.height - 1);
        int d = 0;
        for (int c = 0; c < 3; ++c)
          d = std::max(d, std::abs(int(a.pixels[(size_t(v) * a.width + u) * 3 + c]) -
                                   int(a.pixels[(size_t(y) * a.width + x) * 3 + c])));
        if (d > 24) return true;
      }
    return false;
  };
  size_t changed = 0, off_edge = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (channel_difference(a, b, size_t(y) * a.width + x) <= 3) continue;
      ++changed;
      if (!on_edge(x, y)) ++off_edge;
    }
  INFO("changed " << changed << ", away from any edge " << off_edge);
  CHECK(changed > 100);                                  // the silhouette was filtered
  CHECK(changed < size_t(0.05 * a.width * a.height));    // the rest was left alone
  CHECK(off_edge == 0);
}

TEST_CASE("play --lang fr: a sentence said from the script plays as a track with its phonemes") {
  const fs::path dir = case_dir("say");
  dh::DenseModel model = dh::test::make_test_face(24, 30);
  // The French viseme table names the sample's visemes: give the test face each of them (any pose will do).
  for (const char* label : {"a", "e", "E", "i", "o", "O", "u", "y", "2", "9", "f", "s", "S", "m", "neutral"})
    model.visemes.push_back({label, Eigen::Vector3d(0.5, 0.2, label[0] == 'm' ? 1.0 : 0.0)});
  dh::write_dense_model_glb(dir / "model.glb", model);
  // Two sentences, one after the other (the second hung the player once: espeak_speech.cpp).
  const auto run = play(
      dir, "say Bonjour, ça va ?\nwait 2\nreport\nwait 8\nreport\nsay Un mouton.\nwait 2\nreport\nquit\n",
      "--lang fr --width 320 --height 240");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const auto r = reports(run.output);
  REQUIRE(r.size() == 3);
  CHECK(r[0].at("playing") == "1");
  CHECK(number(r[1], "time") > number(r[0], "time"));
  CHECK((r[0].at("phoneme") != "-" || r[1].at("phoneme") != "-"));  // espeak-ng's phonemes reached the strip
  CHECK(r[2].at("playing") == "1");  // the second sentence playing from its start
  CHECK(number(r[2], "time") < number(r[1], "time"));
}

TEST_CASE("play --audio: at 1x the audio clock is the track time, at other speeds the audio holds (muted)") {
  const fs::path dir = case_dir("audio");
  dh::write_dense_model_glb(dir / "model.glb", dh::test::make_test_face(24, 30));
  dh::write_track_csv(dir / "track.csv", swing_track(0));  // 4 s
  std::vector<std::int16_t> tone(size_t(22050 * 4));
  for (size_t i = 0; i < tone.size(); ++i) tone[i] = std::int16_t(8000 * std::sin(2 * M_PI * 440.0 * double(i) / 22050));
  dh::write_wav(dir / "tone.wav", tone, 22050);
  write_text(dir / "script.txt", "play\nwait 10\nreport\nwait 10\nreport\nspeed 0.5\nwait 10\nreport\nwait 5\nreport\nquit\n");
  const dh::test::XvfbDisplay x;
  // SDL's disk driver plays in real time into a file: a sound card without one.
  const auto run = dh::test::run_command(x.environment() + "SDL_AUDIODRIVER=disk SDL_DISKAUDIOFILE=" +
                                         (dir / "heard.raw").string() + " " + DENSEHEAD_BINARY + " play --validate --model " +
                                         (dir / "model.glb").string() + " --track " + (dir / "track.csv").string() +
                                         " --audio " + (dir / "tone.wav").string() + " --script " +
                                         (dir / "script.txt").string() + " --width 320 --height 240");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const auto r = reports(run.output);
  REQUIRE(r.size() == 4);
  for (int i = 0; i < 2; ++i) {  // 1x: the frame's time came from the audio clock read at the frame's start
    CHECK(r[size_t(i)].at("playing") == "1");
    CHECK(std::abs(number(r[size_t(i)], "time") - number(r[size_t(i)], "audio")) < 1.0 / 60);
  }
  CHECK(number(r[1], "audio") > number(r[0], "audio"));
  // 0.5x: the audio is paused where it was, the picture goes on at half speed on wall time.
  CHECK(number(r[3], "audio") == doctest::Approx(number(r[2], "audio")).epsilon(1e-9));
  CHECK(number(r[3], "time") > number(r[2], "time"));
  CHECK(fs::file_size(dir / "heard.raw") > 0);
}
