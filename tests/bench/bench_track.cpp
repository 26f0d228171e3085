// Track speed for one hour of speech at 120 Hz (432 000 frames): from a phoneme timeline (random French
// phonemes of 50-150 ms with pauses, the bundled fr.visemes table, q = 7) and from markers (a synthetic
// capture of 209 markers, 6 rigid, head motion, the paper's missing pattern; the model = its true mean and
// modes), and `say`'s work for about a minute of French text (espeak-ng synthesis + the track). Best of 3 for
// the timeline, one run for the markers (the capture alone is 1 GB) and the speech. Prints wall time and time
// per minute of speech.
//
//   bench_track [SECONDS=3600]
#include <chrono>
#include <cstdio>
#include <random>
#include <string>

#include "sparse/synthetic_capture.h"
#include "speech/espeak_speech.h"
#include "track/coarticulation.h"
#include "track/marker_track.h"
#include "track/viseme_table.h"

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

dh::PhonemeTimeline random_timeline(double seconds, std::mt19937& rng) {
  const char* phones[] = {"a", "e", "ɛ", "i", "o", "ɔ", "u", "y", "ø", "œ", "ə", "ɑ̃",
                          "ɛ̃", "ɔ̃", "p", "b", "t", "d", "k", "g", "f", "v", "s", "z",
                          "ʃ", "ʒ", "m", "n", "ɲ", "l", "ʁ", "j", "w", "ɥ"};
  std::uniform_int_distribution<int> pick(0, int(std::size(phones)) - 1);
  std::uniform_real_distribution<double> duration(0.05, 0.15), u(0, 1);
  dh::PhonemeTimeline t;
  t.source = "random";
  for (double at = 0; at < seconds;) {
    if (u(rng) < 0.03) at += 0.2 + 0.5 * u(rng);  // a pause
    const double d = duration(rng);
    t.intervals.push_back({at, at + d, phones[pick(rng)], 0});
    at += d;
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::stod(argv[1]) : 3600.0;
  std::mt19937 rng(5);
  const dh::VisemeTable table = dh::read_viseme_table(DENSEHEAD_SOURCE_DIR "/assets/visemes/fr.visemes");
  std::vector<Eigen::VectorXd> targets;
  for (size_t c = 0; c < table.classes.size(); ++c) targets.push_back(Eigen::VectorXd::Random(7) * 20);
  const dh::PhonemeTimeline timeline = random_timeline(seconds, rng);
  double best = 1e30;
  int frames = 0;
  for (int k = 0; k < 3; ++k) {
    const auto start = std::chrono::steady_clock::now();
    const dh::CoarticulationResult r = dh::coarticulate(timeline, table, targets, dh::default_mode_names(7));
    best = std::min(best, seconds_since(start));
    frames = r.track.frame_count();
  }
  std::printf(
      "track from a timeline: %.0f s of speech, %zu phonemes, %d frames at 120 Hz: %.3f s wall (best of 3), "
      "%.2f ms per minute of speech\n",
      seconds, timeline.intervals.size(), frames, best, 1e3 * best / (seconds / 60));

  dh::test::SyntheticCaptureOptions o;
  o.frames = static_cast<int>(seconds * 120);
  auto start = std::chrono::steady_clock::now();
  const dh::test::SyntheticCapture capture = dh::test::make_synthetic_capture(o);
  std::printf("  (synthetic capture of %d frames x %d markers made in %.1f s)\n", o.frames, o.markers,
              seconds_since(start));
  dh::SparseModel model;
  model.labels = capture.markers.labels;
  model.mean = capture.mean;
  model.modes = capture.basis;
  model.sigma = Eigen::Map<const Eigen::VectorXd>(o.sigma.data(), o.modes);
  model.rigid_markers = capture.rigid;
  model.rigid_reference.resize(Eigen::Index(capture.rigid.size()), 3);
  for (size_t k = 0; k < capture.rigid.size(); ++k)
    model.rigid_reference.row(Eigen::Index(k)) = capture.mean.segment<3>(3 * capture.rigid[k]).transpose();
  start = std::chrono::steady_clock::now();
  const dh::MarkerTrackResult r = dh::track_from_markers(capture.markers, model);
  const double wall = seconds_since(start);
  std::printf(
      "track from markers: %d frames x %d markers: %.3f s wall (head motion + per-frame solve), %.2f ms per "
      "minute of speech; residual %.3f mm RMS on average\n",
      r.track.frame_count(), o.markers, wall, 1e3 * wall / (seconds / 60), r.residual_rms.mean());

  std::string text;
  for (int k = 0; k < 12; ++k)
    text +=
        "Bonjour, je suis une tête parlante. Je lis ce texte pour mesurer le temps que prend la synthèse de "
        "la "
        "parole et du mouvement des lèvres. ";
  start = std::chrono::steady_clock::now();
  const dh::Speech speech = dh::synthesize_speech(text);
  const double synthesis = seconds_since(start);
  dh::CoarticulationOptions options;
  options.end_time = speech.duration();
  const dh::CoarticulationResult said =
      dh::coarticulate(speech.timeline, table, targets, dh::default_mode_names(7), options);
  const double total = seconds_since(start);
  std::printf(
      "say: %.1f s of French speech (%zu phonemes): espeak-ng %.3f s, + track %.3f s wall; %.0f ms per "
      "minute of "
      "speech (%d frames)\n",
      speech.duration(), speech.timeline.intervals.size(), synthesis, total - synthesis,
      1e3 * total / (speech.duration() / 60), said.track.frame_count());
  return 0;
}
