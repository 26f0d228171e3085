// The player's transport (player/playback_clock.h): speed, A–B loop, pause, frame steps, seek, the end.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "common/error.h"
#include "playback_clock.h"

namespace {

// Advances in frame-loop steps of `frame_seconds` for `wall_seconds` in total.
void run_for(dh::PlaybackClock& clock, double wall_seconds, double frame_seconds = 1.0 / 60) {
  const int frames = static_cast<int>(std::lround(wall_seconds / frame_seconds));
  for (int i = 0; i < frames; ++i) clock.advance(frame_seconds);
}

std::string error_of(auto&& call) {
  try {
    call();
  } catch (const dh::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("playback clock: time advances at the set speed within 0.1 %") {
  for (double speed : {0.1, 0.25, 0.5, 1.0, 1.5, 2.0}) {
    dh::PlaybackClock clock(600.0);
    CHECK(clock.set_speed(speed) == speed);
    clock.play();
    run_for(clock, 10.0);  // 600 frames of 1/60 s
    CAPTURE(speed);
    CHECK(std::abs(clock.time() - 10.0 * speed) <= 1e-3 * 10.0 * speed);
  }
}

TEST_CASE("playback clock: speed is clamped to 0.1 to 2 and reported") {
  dh::PlaybackClock clock(10.0);
  CHECK(clock.set_speed(5.0) == dh::PlaybackClock::max_speed);
  CHECK(clock.speed() == 2.0);
  CHECK(clock.set_speed(0.0) == dh::PlaybackClock::min_speed);
  CHECK(clock.set_speed(-3.0) == 0.1);
  CHECK(!error_of([&] { clock.set_speed(std::nan("")); }).empty());
  // Audio drives the time only at exactly 1× (other speeds are muted).
  clock.play();
  CHECK(!clock.audio_drives_time());
  clock.set_speed(1.0);
  CHECK(clock.audio_drives_time());
  clock.pause();
  CHECK(!clock.audio_drives_time());
}

TEST_CASE("playback clock: an A-B loop wraps and stays within a to b (b excluded)") {
  dh::PlaybackClock clock(60.0);
  clock.loop(2.0, 2.5);
  clock.play();
  run_for(clock, 1.9);
  CHECK(clock.time() == doctest::Approx(1.9).epsilon(1e-9));  // before a: plays into the loop
  bool wrapped = false;
  for (int i = 0; i < 10000; ++i) {
    // Frame times up to 1.3 s, i.e. larger than b − a = 0.5 s (a stalled frame).
    const double elapsed = (i % 97 == 0) ? 1.3 : 0.001 * (1 + i % 33);
    wrapped |= clock.advance(elapsed) == dh::ClockStep::wrapped;
    if (i > 0) {  // the first step may still be before a
      REQUIRE(clock.time() >= 2.0);
      REQUIRE(clock.time() < 2.5);
    }
  }
  CHECK(wrapped);
  CHECK(clock.playing());

  // The overshoot carries into the loop: 2.4 + 0.3 → 2.2; 2.4 + 1.3 (2.6 loops) → 2.2.
  clock.seek(2.4);
  CHECK(clock.advance(0.3) == dh::ClockStep::wrapped);
  CHECK(clock.time() == doctest::Approx(2.2).epsilon(1e-12));
  clock.seek(2.4);
  clock.advance(1.3);
  CHECK(clock.time() == doctest::Approx(2.2).epsilon(1e-12));

  // Audio time past b wraps as well (the player then re-seeks the audio).
  CHECK(clock.sync_to_audio(2.55) == dh::ClockStep::wrapped);
  CHECK(clock.time() == doctest::Approx(2.05).epsilon(1e-12));
  clock.clear_loop();
  CHECK(clock.advance(1.0) == dh::ClockStep::continued);
  CHECK(clock.time() == doctest::Approx(3.05).epsilon(1e-12));
}

TEST_CASE("playback clock: a bad A-B loop is rejected with both values named") {
  dh::PlaybackClock clock(10.0);
  const std::string reversed = error_of([&] { clock.loop(3.0, 1.5); });
  CHECK(reversed.find("A before B") != std::string::npos);
  CHECK(reversed.find("A = 3.000 s") != std::string::npos);
  CHECK(reversed.find("B = 1.500 s") != std::string::npos);
  const std::string empty = error_of([&] { clock.loop(2.0, 2.0); });
  CHECK(empty.find("A = 2.000 s, B = 2.000 s") != std::string::npos);
  const std::string outside = error_of([&] { clock.loop(8.0, 12.0); });
  CHECK(outside.find("within the track") != std::string::npos);
  CHECK(outside.find("B = 12.000 s") != std::string::npos);
  CHECK(!error_of([&] { clock.loop(-1.0, 2.0); }).empty());
  CHECK(!error_of([&] { clock.loop(std::nan(""), 2.0); }).empty());
  CHECK(!clock.loop_range());  // nothing was set
  clock.loop(1.0, 10.0);
  REQUIRE(clock.loop_range());
  CHECK(clock.loop_range()->a == 1.0);
  CHECK(clock.loop_range()->b == 10.0);
}

TEST_CASE("playback clock: pause holds the time, for wall time and audio time alike") {
  dh::PlaybackClock clock(10.0);
  clock.play();
  clock.advance(1.25);
  clock.pause();
  CHECK(clock.advance(5.0) == dh::ClockStep::continued);
  CHECK(clock.sync_to_audio(7.0) == dh::ClockStep::continued);
  CHECK(clock.time() == 1.25);
  CHECK(!clock.playing());
  clock.play();
  clock.advance(0.5);
  CHECK(clock.time() == 1.75);
  clock.advance(-1.0);  // a wall clock does not run back
  CHECK(clock.time() == 1.75);
}

TEST_CASE("playback clock: a step moves exactly 1/fps, pauses, and stops at the ends") {
  dh::PlaybackClock clock(2.0);
  clock.seek(1.0);
  clock.play();
  clock.step(1, 30.0);
  CHECK(!clock.playing());
  CHECK(clock.time() == 1.0 + 1.0 / 30.0);
  clock.step(-1, 30.0);
  CHECK(clock.time() == doctest::Approx(1.0).epsilon(1e-15));
  clock.seek(0.5);
  clock.step(-1, 120.0);
  CHECK(clock.time() == 0.5 - 1.0 / 120.0);
  clock.step(-1000, 120.0);
  CHECK(clock.time() == 0.0);
  clock.step(1000, 120.0);
  CHECK(clock.time() == 2.0);
  CHECK(!error_of([&] { clock.step(1, 0.0); }).empty());
}

TEST_CASE("playback clock: seek clamps to 0 to duration") {
  dh::PlaybackClock clock(4.0);
  clock.seek(-2.0);
  CHECK(clock.time() == 0.0);
  clock.seek(9.0);
  CHECK(clock.time() == 4.0);
  clock.seek(3.5);
  CHECK(clock.time() == 3.5);
  CHECK(!error_of([&] { clock.seek(std::nan("")); }).empty());
  CHECK(!error_of([] { dh::PlaybackClock bad(0.0); }).empty());
}

TEST_CASE("playback clock: the end of the track stops playback, or loops the whole track when asked") {
  dh::PlaybackClock clock(3.0);
  clock.play();
  clock.advance(2.9);
  CHECK(clock.advance(0.2) == dh::ClockStep::reached_end);
  CHECK(clock.time() == 3.0);
  CHECK(!clock.playing());
  CHECK(clock.advance(1.0) == dh::ClockStep::continued);
  CHECK(clock.time() == 3.0);
  clock.play();  // a finished track plays again from its start
  CHECK(clock.time() == 0.0);

  clock.set_repeat(true);
  clock.advance(2.9);
  CHECK(clock.advance(0.2) == dh::ClockStep::wrapped);
  CHECK(clock.time() == doctest::Approx(0.1).epsilon(1e-12));
  CHECK(clock.playing());
  CHECK(clock.sync_to_audio(3.0) == dh::ClockStep::wrapped);
  CHECK(clock.time() == 0.0);
}
