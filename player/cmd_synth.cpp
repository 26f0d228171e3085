// densehead synth: writes the sample dataset with ground truth (offline/synth/sample_dataset.h).
#include <cstdio>
#include <string>

#include "command.h"
#include "common/error.h"
#include "synth/face_basis.h"
#include "synth/sample_dataset.h"

namespace {

// Over 80 lines: one declaration per command-line option (its help, range and default), then the options
// filled from them; splitting the list would only scatter it.
std::function<int()> setup(CLI::App& app) {
  struct Args {
    std::string out, capture = "apfel", assets;
    std::uint64_t seed = 1;
    int repeat = 1, frames = 0, texture = 1024;
    bool no_scans = false, quiet = false;
    std::string lip_markers = "contour", head_placement = "spread";
    int head_markers = 12;
    double weld_lips = 0;
    double head_motion_speed = 1, head_motion_scale = 1, face_scale = 1;
    std::string scan_units = "mm";
  };
  auto args = std::make_shared<Args>();
  app.description(
      "Write the sample dataset with ground truth: the ICT face driven by a real Live Link capture, seen as\n"
      "a 120 Hz marker capture (~209 markers, 45 on the lips, HEAD* rigid markers; head motion, 0.2 mm\n"
      "noise, the paper's occlusions) and as 15 re-tessellated, textured viseme scans in their own scanner\n"
      "coordinates. Same seed and options -> byte-identical files. DIR/README says what each file is.");
  app.add_option("--out", args->out, "Output folder (created if needed)")->required();
  app.add_option("--capture", args->capture,
                 "Live Link capture driving the face: apfel or facial (bundled), or a Live Link Face CSV")
      ->capture_default_str();
  app.add_option("--seed", args->seed, "Seed of every random choice (noise, occlusion, scans)")
      ->check(dh::kNonNegative)
      ->capture_default_str();
  auto* repeat = app.add_option("--repeat", args->repeat, "Play the capture K times (forward, backward, …)")
                     ->check(dh::kPositive)
                     ->capture_default_str();
  app.add_option("--frames", args->frames, "Exactly T frames at 120 Hz instead (the capture extended or cut)")
      ->check(dh::kPositive)
      ->excludes(repeat);
  app.add_option("--texture-size", args->texture, "Scan texture width = height (texels)")
      ->check(CLI::Range(16, 8192))
      ->capture_default_str();
  app.add_flag("--no-scans", args->no_scans, "Markers and truth only");
  app.add_option("--lip-markers", args->lip_markers,
                 "Lip markers: contour (along the outer and inner lip contours, as the paper painted them) or\n"
                 "spread (as many, spread over the most moving lip skin inside triangles, none on a contour)")
      ->check(CLI::IsMember({"contour", "spread"}))
      ->capture_default_str();
  app.add_option("--head-markers", args->head_markers, "Number of rigid HEAD* markers")
      ->check(CLI::Range(3, 40))
      ->capture_default_str();
  app.add_option("--head-placement", args->head_placement,
                 "Rigid markers: spread (forehead, temples, nose bridge) or forehead (forehead only)")
      ->check(CLI::IsMember({"spread", "forehead"}))
      ->capture_default_str();
  app.add_option("--weld-lips", args->weld_lips,
                 "Scans: weld touching lips into one surface where the mouth opening's edges are within MM (0 = "
                 "never)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--head-motion-speed", args->head_motion_speed,
                 "The synthesized head motion's frequencies x this (e.g. 4: a fast-moving head)")
      ->check(CLI::Range(0.1, 20.0))
      ->capture_default_str();
  app.add_option("--head-motion-scale", args->head_motion_scale,
                 "The head motion's angles and translation x this (0: a still head)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--face-scale", args->face_scale, "The face scaled by this about the head frame's origin (e.g. 0.8, 1.2)")
      ->check(CLI::Range(0.5, 2.0))
      ->capture_default_str();
  app.add_option("--scan-units", args->scan_units, "The scans' length unit (m: written in metres; build them with --scale)")
      ->check(CLI::IsMember({"mm", "m"}))
      ->capture_default_str();
  app.add_option("--assets", args->assets, "Assets folder (default: $DENSEHEAD_ASSETS or the source tree's assets/)");
  app.add_flag("-q,--quiet", args->quiet, "No progress on stderr");
  return [args]() {
    dh::SynthOptions options;
    options.assets_dir = args->assets.empty() ? dh::default_assets_dir(DENSEHEAD_SOURCE_DIR "/assets")
                                              : std::filesystem::path(args->assets);
    options.capture = args->capture;
    options.seed = args->seed;
    options.repeat = args->repeat;
    options.frames = args->frames;
    options.texture_size = args->texture;
    options.scans = !args->no_scans;
    options.layout.lip_placement = args->lip_markers == "spread" ? dh::LipPlacement::Spread : dh::LipPlacement::Contour;
    options.layout.head = args->head_markers;
    options.layout.head_placement =
        args->head_placement == "forehead" ? dh::HeadPlacement::Forehead : dh::HeadPlacement::Spread;
    options.weld_lips_mm = args->weld_lips;
    options.head_motion_speed = args->head_motion_speed;
    options.head_motion_scale = args->head_motion_scale;
    options.face_scale = args->face_scale;
    options.scan_units_per_mm = args->scan_units == "m" ? 0.001 : 1.0;
    if (!args->quiet) options.progress = [](std::string_view line) {
      std::fprintf(stderr, "synth: %.*s\n", static_cast<int>(line.size()), line.data());
    };
    const dh::SampleDataset dataset = dh::synthesize_sample(options);
    dh::write_sample(args->out, dataset);
    const auto& s = dataset.stats;
    std::printf("wrote %s: %d frames x %d markers, %zu scans (seed %llu, capture %s)\n"
                "  always seen %.1f %%, seen 70-95 %% %.1f %%, seen < 50 %% %.1f %%; %.1f %% of missing on lips\n",
                args->out.c_str(), s.frames, s.markers, dataset.scans.size(),
                static_cast<unsigned long long>(args->seed), dataset.capture_name.c_str(), 100 * s.always_fraction,
                100 * s.partly_fraction, 100 * s.rarely_fraction, 100 * s.lip_share_of_missing);
    return 0;
  };
}

const dh::CommandRegistration registration{{"synth", "Write the sample dataset with ground truth", 10, setup}};

}  // namespace
