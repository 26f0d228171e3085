// The player's window-free parts: the script parser, the session's pose and camera, and the learner-vs-
// reference comparison (play_script.h, play_session.h, track_comparison.h).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"
#include "engine/engine_test_support.h"
#include "play_script.h"
#include "play_session.h"
#include "track_comparison.h"

namespace {

std::string error_of(const std::string& script) {
  try {
    dh::parse_script(script, "s.txt");
  } catch (const dh::Error& e) {
    return e.what();
  }
  return "";
}

dh::Track sine_track(int q, int k, double delay_s, const std::string& phoneme_every_half_second = "") {
  dh::Track t;
  const int frames = 240;  // 0 … 1.99 s: four half-second phonemes
  t.times.resize(frames);
  t.coefficients = dh::TrackMatrix::Zero(frames, q);
  t.mode_names = dh::default_mode_names(q);
  for (int i = 0; i < frames; ++i) {
    t.times[i] = i / 120.0;
    t.coefficients(i, k) = float(std::sin(2 * M_PI * (t.times[i] - delay_s)));
    if (!phoneme_every_half_second.empty())
      t.phonemes.push_back(std::string(1, phoneme_every_half_second[size_t(t.times[i] / 0.5) % phoneme_every_half_second.size()]));
  }
  return t;
}

}  // namespace

TEST_CASE("player script: every command parses with its arguments, numbers checked") {
  const auto c = dh::parse_script(
      "wait 3\nset mode1 -2.5  # comment\nviseme u\nplay\nseek 1.5\nspeed 0.5\nloop 0.5 1.2\nloop off\ncamera mouth\n"
      "orbit 30 -10 1.5\ntoggle ui off\nresize 800 600\nsay Bonjour, ça va ?\nscreenshot out.png\nreport\nquit\n",
      "s.txt");
  REQUIRE(c.size() == 16);
  CHECK(c[0].numbers == std::vector<double>{3});
  CHECK(c[1].args[0] == "mode1");
  CHECK(c[1].numbers == std::vector<double>{-2.5});
  CHECK(c[6].numbers == std::vector<double>{0.5, 1.2});
  CHECK(c[7].numbers.empty());
  CHECK(c[9].numbers == std::vector<double>{30, -10, 1.5});
  CHECK(c[12].args == std::vector<std::string>{"Bonjour, ça va ?"});
  CHECK(c[13].line == 14);
}

TEST_CASE("player script: bad lines are errors naming the file and the line") {
  CHECK(error_of("wait 2\nfly away\n").find("s.txt: at line 2: unknown command 'fly'") != std::string::npos);
  CHECK(error_of("wait\n").find("line 1: wait takes 1 argument(s), got 0") != std::string::npos);
  CHECK(error_of("wait 1.5\n").find("whole number") != std::string::npos);
  CHECK(error_of("seek soon\n").find("expected a number, got 'soon'") != std::string::npos);
  CHECK(error_of("\n\nloop 2 1\n").find("line 3: loop needs A < B") != std::string::npos);
  CHECK(error_of("toggle sound on\n").find("toggle takes") != std::string::npos);
  CHECK(error_of("resize 8 8\n").find("16 to 16384") != std::string::npos);
  CHECK(error_of("step 1.5\n").find("whole number of frames") != std::string::npos);
  CHECK(error_of("heatscale 40\n").find("0.5 to 20 mm") != std::string::npos);
  CHECK(error_of("say\n").find("say") != std::string::npos);
}

TEST_CASE("player session: sliders in sigma units, clamped, visemes, the track until a slider is taken") {
  dh::DenseModel model = dh::test::make_test_face(16, 20);
  model.sigma << 2.0, 1.0, 0.5;
  model.visemes = {{"m", Eigen::Vector3d(0.5, -1.0, 0.25)}};
  dh::PlaySession session(model);
  session.set_mode(0, 1.5);
  CHECK(session.alpha()[0] == doctest::Approx(3.0f));  // 1.5 σ with σ = 2
  session.set_mode(2, 9.0);
  CHECK(session.mode_sigmas(2) == doctest::Approx(3.0));  // clamped to +3σ as the slider
  // A viseme past 3σ (8σ on mode 2) widens that slider to reach it, and no other.
  model.visemes.push_back({"u", Eigen::Vector3d(0.0, 0.0, 4.0)});
  dh::PlaySession wide(model);
  CHECK(wide.modes()[0].range_sigmas == 3.0);
  CHECK(wide.modes()[2].range_sigmas == 8.0);
  wide.set_mode(2, 9.0);
  CHECK(wide.mode_sigmas(2) == doctest::Approx(8.0));
  wide.set_viseme("u");
  CHECK(std::abs(wide.mode_sigmas(2)) <= wide.modes()[2].range_sigmas);
  session.set_viseme("m");
  CHECK(session.alpha()[1] == doctest::Approx(-1.0f));
  try {
    session.set_viseme("zz");
    FAIL("expected an error");
  } catch (const dh::Error& e) {
    CHECK(std::string(e.what()).find("it has: m") != std::string::npos);
  }
  session.set_track(sine_track(3, 0, 0.0), "t.csv");
  CHECK_FALSE(session.manual());
  session.clock()->seek(0.25);
  CHECK(session.alpha()[0] == doctest::Approx(1.0f).epsilon(1e-4));  // sin(π/2)
  session.set_mode(1, 1.0);  // taking a slider holds the pose and pauses
  CHECK(session.manual());
  CHECK_FALSE(session.clock()->playing());
  CHECK(session.alpha()[0] == doctest::Approx(1.0f).epsilon(1e-4));  // started from what was on screen
  CHECK_THROWS_AS(session.set_track(sine_track(2, 0, 0.0), "two.csv"), dh::Error);
}

TEST_CASE("player session: the mouth close-up frames the moving region, closer than the front view") {
  const dh::DenseModel model = dh::test::make_test_face(40, 50);
  dh::PlaySession session(model);
  const dh::Camera front = session.camera(1.5f);
  session.view.preset = dh::CameraView::mouth;
  const dh::Camera mouth = session.camera(1.5f);
  // The test face's modes move its lower half (jaw, mouth corners, lips: y < −20 mm): the close-up looks
  // there, from nearer.
  CHECK(mouth.eye.y < -20.0f);
  CHECK(glm::length(mouth.eye - glm::vec3(0, -45, 60)) < 0.7f * glm::length(front.eye - glm::vec3(0, -45, 60)));

  // With a mouth cavity (head_parts.h) the close-up looks at it: at the lips, not at the chin the jaw moves
  // furthest. A cavity 20 mm above the moving region's middle moves the eye up with it.
  dh::DenseModel with_cavity = model;
  dh::ModelPart cavity;
  cavity.name = "mouth_cavity";
  cavity.mesh.positions.resize(2, 3);
  cavity.mesh.positions << -15.0f, -10.0f, 5.0f, 15.0f, -2.0f, 0.0f;  // centre (0, −6, 2.5)
  with_cavity.parts.push_back(cavity);
  dh::PlaySession at_cavity(with_cavity);
  at_cavity.view.preset = dh::CameraView::mouth;
  const dh::Camera lips = at_cavity.camera(1.5f);
  CHECK(lips.eye.x == doctest::Approx(0.0f).epsilon(1e-3));
  CHECK(lips.eye.y == doctest::Approx(-6.0f).epsilon(1e-3));
  CHECK(lips.eye.y > mouth.eye.y + 10.0f);
}

TEST_CASE("track comparison: itself differs by zero, a delayed track is ranked by phoneme, largest first") {
  const dh::DenseModel model = dh::test::make_test_face(16, 20);
  const dh::Track reference = sine_track(3, 2, 0.0, "abcd");
  const dh::TrackComparison same = dh::compare_tracks(model.position_modes, reference, reference);
  REQUIRE(same.by_phoneme.size() == 4);
  for (double d : same.frame_max_mm) CHECK(d == 0.0);
  const dh::TrackComparison late = dh::compare_tracks(model.position_modes, reference, sine_track(3, 2, 0.25));
  REQUIRE(late.by_phoneme.size() == 4);
  for (size_t i = 1; i < late.by_phoneme.size(); ++i) CHECK(late.by_phoneme[i - 1].max_mm >= late.by_phoneme[i].max_mm);
  // sin(2πt) − sin(2π(t − ¼)) = √2·sin(2πt + π/4)... its peak √2 times the lips' largest displacement.
  double lips = 0;
  for (int v = 0; v < model.vertex_count(); ++v) lips = std::max(lips, double(std::abs(model.position_modes(3 * v + 2, 2))));
  CHECK(late.by_phoneme.front().max_mm == doctest::Approx(std::sqrt(2.0) * lips).epsilon(0.01));
  CHECK(late.by_phoneme.front().worst_vertex >= 0);
  CHECK_THROWS_AS(dh::compare_tracks(model.position_modes, reference, sine_track(2, 0, 0.0)), dh::Error);
}

TEST_CASE(
    "player session: the heat map's scale from the comparison, and a note for tracks of unequal length") {
  const dh::DenseModel model = dh::test::make_test_face(16, 20);
  dh::PlaySession session(model);
  session.set_track(sine_track(3, 2, 0.0, "abcd"), "reference.csv");
  session.set_compare_track(sine_track(3, 2, 0.25), "late.csv");
  // The 90th percentile of the frames' largest differences, rounded up to half a millimetre.
  std::vector<double> largest = session.comparison().frame_max_mm;
  std::sort(largest.begin(), largest.end());
  const double p90 = largest[size_t(0.9 * double(largest.size() - 1))];
  CHECK(session.view.heat_full_scale_mm == doctest::Approx(std::ceil(2 * p90) / 2));
  CHECK(session.view.heat_full_scale_mm >= p90);
  CHECK(session.comparison_note().empty());  // both 1.99 s
  // A learner's track half as long: said, with both lengths.
  dh::Track short_track = sine_track(3, 2, 0.25);
  short_track.times.conservativeResize(120);
  short_track.coefficients.conservativeResize(120, 3);
  session.set_compare_track(short_track, "short.csv");
  CHECK(session.comparison_note().find("lasts 0.99 s, the track 1.99 s") != std::string::npos);
}
