// densehead render: plays a coefficient track on a dense model with the Vulkan engine and writes frames
// (EXR with data layers, or PNG), optionally an MP4 (ffmpeg), or a mode sheet (mean and mean ± 3σ_k).
//
//   densehead render --model model.glb --track TRACK.csv --out DIR [--format exr|png] [--fps F] ...
//   densehead render --model model.glb --mode-sheet modes.png
//
// Track: CSV `time,<one column per mode>[,phoneme]` (track/track_csv.h). Without --fps one frame per row;
// with --fps the coefficients are linearly interpolated at t0 + i/F (the phoneme is the one of the row at or
// before t).
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "command.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/dense_model_io.h"
#include "formats/exr_io.h"
#include "formats/mesh_io.h"
#include "formats/wav_io.h"
#include "headless_renderer.h"
#include "interrupt.h"
#include "shell_word.h"
#include "srgb_image.h"
#include "track/track_csv.h"

namespace {

namespace fs = std::filesystem;

// Frame i of the output: time, coefficients, phoneme.
struct Frame {
  int index;
  double time;
  std::vector<float> alpha;
  std::string phoneme;
};

// Without --fps one frame per row; with it the track resampled (track/track.h: linear interpolation).
std::vector<Frame> frames_of(const dh::Track& track, double fps) {
  const dh::Track played = fps > 0 ? dh::resample_track(track, fps) : track;
  std::vector<Frame> frames;
  for (int i = 0; i < played.frame_count(); ++i) {
    const auto row = played.coefficients.row(i);
    frames.push_back({i, played.times[i], std::vector<float>(row.data(), row.data() + row.size()),
                      played.has_phonemes() ? played.phonemes[size_t(i)] : ""});
  }
  return frames;
}

// "A:B" (B exclusive; either may be empty) -> [a, b) clamped to [0, count).
std::pair<int, int> parse_range(const std::string& text, int count) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw dh::Error("--frames: expected A:B (first frame, one past the last), got '" + text + "'");
  auto part = [&](const std::string& s, int fallback) {
    if (s.empty()) return fallback;
    try {
      size_t used = 0;
      const int v = std::stoi(s, &used);
      if (used != s.size() || v < 0) throw std::invalid_argument(s);
      return v;
    } catch (const std::exception&) {
      throw dh::Error("--frames: expected non-negative integers in A:B, got '" + text + "'");
    }
  };
  const int a = part(text.substr(0, colon), 0), b = std::min(part(text.substr(colon + 1), count), count);
  if (a >= b) throw dh::Error("--frames " + text + ": empty range (the track has " + std::to_string(count) + " frames)");
  return {a, b};
}

// Creates `dir` if needed and checks that files can be created in it, before any rendering starts.
void prepare_output_folder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw dh::Error(dir.string() + ": cannot create the output folder" + (ec ? ": " + ec.message() : ""));
  const fs::path probe = dir / (".densehead-probe-" + std::to_string(::getpid()));
  std::FILE* f = std::fopen(probe.c_str(), "wb");
  if (!f) throw dh::Error(dir.string() + ": output folder is not writable");
  std::fclose(f);
  fs::remove(probe, ec);
}

// Moves the staged frames into the output folder, each by one rename (same file system): the step after
// which the run's frames replace an earlier run's.
void move_frames_into_place(const fs::path& staging, const fs::path& out) {
  std::vector<fs::path> staged;
  for (const auto& entry : fs::directory_iterator(staging)) staged.push_back(entry.path());
  for (const fs::path& frame : staged) {
    std::error_code ec;
    fs::rename(frame, out / frame.filename(), ec);
    if (ec) throw dh::Error((out / frame.filename()).string() + ": cannot write: " + ec.message());
  }
  // An earlier run's frames that this one did not replace would pass for part of this sequence.
  std::vector<std::string> earlier;
  for (const auto& entry : fs::directory_iterator(out)) {
    const std::string name = entry.path().filename().string();
    const bool frame = name.starts_with("frame_") && (name.ends_with(".exr") || name.ends_with(".png"));
    if (frame &&
        std::none_of(staged.begin(), staged.end(), [&](const fs::path& p) { return p.filename() == name; }))
      earlier.push_back(name);
  }
  if (!earlier.empty()) {
    std::sort(earlier.begin(), earlier.end());
    std::fprintf(stderr,
                 "densehead: warning: %s: %zu frame files from an earlier run are still there (%s … %s), not "
                 "part of this one's %zu\n",
                 out.string().c_str(), earlier.size(), earlier.front().c_str(), earlier.back().c_str(),
                 staged.size());
  }
}

void check_model(const dh::DenseModel& model, const fs::path& path) {
  if (model.vertex_count() == 0 || model.mean.triangle_count() == 0)
    throw dh::file_error(path.string(), "", "the model has no triangle mesh");
  if (model.mode_count() == 0)
    throw dh::file_error(path.string(), "",
                         "the model has no morph targets (dense modes); render needs a model written by "
                         "`densehead build`");
}

int run_ffmpeg(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string quote(const fs::path& p) {
  return dh::shell_word(p.string());
}

void check_validation(const dh::HeadlessRenderer& /*renderer*/) {
  const dh::ValidationCounts counts = dh::validation_totals();
  if (counts.errors + counts.warnings > 0)
    throw dh::Error("Vulkan validation reported " + std::to_string(counts.errors) + " error(s) and " +
                    std::to_string(counts.warnings) + " warning(s) (see above)");
}

// Mode sheet (paper Fig. 4): one column per mode, rows mean − 3σ_k, mean, mean + 3σ_k.
void write_mode_sheet(const dh::DenseModel& model, const fs::path& out, dh::HeadlessOptions options, int cell,
                      bool quiet) {
  options.width = options.height = cell;
  options.data_channels = false;  // PNG: colour only
  dh::HeadlessRenderer renderer(model, options);
  const int q = model.mode_count(), gap = 4;
  dh::Image sheet;
  sheet.width = q * cell + (q + 1) * gap;
  sheet.height = 3 * cell + 4 * gap;
  sheet.channels = 3;
  sheet.pixels.assign(size_t(sheet.width) * sheet.height * 3, 255);
  for (int k = 0; k < q; ++k) {
    double sigma = k < model.sigma.size() ? model.sigma[k] : 0.0;
    if (!(sigma > 0)) sigma = 1.0;  // no σ recorded: one unit of α
    for (int row = 0; row < 3; ++row) {
      std::vector<float> alpha(q, 0.0f);
      alpha[k] = static_cast<float>((row - 1) * 3.0 * sigma);
      const dh::Image img = dh::srgb8_image(renderer.render(alpha), false, 0.02f);
      const int x0 = gap + k * (cell + gap), y0 = gap + row * (cell + gap);
      for (int y = 0; y < cell; ++y)
        std::copy_n(&img.pixels[size_t(y) * cell * 3], size_t(cell) * 3,
                    &sheet.pixels[(size_t(y0 + y) * sheet.width + x0) * 3]);
    }
    if (!quiet) std::fprintf(stderr, "render: mode sheet %d/%d\n", k + 1, q);
  }
  if (renderer.context().validation_enabled()) check_validation(renderer);
  dh::write_png(out, sheet);
  std::printf("wrote %s: %d modes x (mean - 3 sigma, mean, mean + 3 sigma), %dx%d\n", out.c_str(), q, sheet.width,
              sheet.height);
}

struct Args {
  std::string model, track, out, format = "exr", frames, camera = "front", mode_sheet, video, audio;
  std::string exr_compression = "zip";
  int threads = 0;
  int width = 1280, height = 720, msaa = 4, cell = 256;
  double fps = 0;
  bool wireframe = false, markers = false, validate = false, quiet = false;
};

// The audio to mux, read before any frame is rendered: a WAV by our reader (the player's: it names the chunk
// and byte where the file goes wrong), anything else by ffprobe, which must find an audio stream in it.
void check_audio(const std::string& audio) {
  std::string lower = audio;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower.ends_with(".wav")) {
    dh::read_wav(audio);
    return;
  }
  const std::string probe =
      "ffprobe -v error -select_streams a -show_entries stream=codec_type -of csv=p=0 " + quote(audio) +
      " 2>/dev/null | grep -q audio";
  if (run_ffmpeg(probe) != 0)
    throw dh::Error(audio +
                    ": no audio stream ffmpeg can read (expected a WAV, or audio ffprobe recognises)");
}

// Everything the user gave is checked before anything is written.
void check_arguments(const Args& args) {
  if (args.mode_sheet.empty() && args.track.empty()) throw dh::Error("render: give --track (with --out or --video) or --mode-sheet");
  if (!args.mode_sheet.empty() && !args.track.empty()) throw dh::Error("render: --track and --mode-sheet exclude each other");
  if (!args.track.empty() && args.out.empty() && args.video.empty()) throw dh::Error("render: --track needs --out DIR or --video OUT.mp4");
  if (!args.audio.empty() && args.video.empty()) throw dh::Error("render: --audio needs --video");
  if (!args.audio.empty() && !fs::is_regular_file(args.audio)) throw dh::Error(args.audio + ": cannot open the audio file");
  try {
    dh::parse_camera_view(args.camera);
  } catch (const dh::Error& e) {
    throw dh::Error(std::string("--camera: ") + e.what());
  }
  if (!args.audio.empty()) check_audio(args.audio);
}

dh::HeadlessOptions renderer_options(const Args& args) {
  dh::HeadlessOptions options;
  options.width = args.width;
  options.height = args.height;
  options.msaa = args.msaa;
  options.camera.view = dh::parse_camera_view(args.camera);
  options.wireframe = args.wireframe;
  options.markers = args.markers;
  if (args.validate) options.gpu.validation = true;
  if (args.quiet) options.gpu.log = [](const std::string&) {};
  return options;
}

// The frames to render: the track (resampled at --fps), cut to --frames; `fps` gets the frame rate.
std::vector<Frame> frames_to_render(const Args& args, const dh::DenseModel& model, double& fps) {
  const dh::Track track = dh::read_track_csv(args.track);
  if (track.mode_count() != model.mode_count())
    throw dh::file_error(args.track, "line 1",
                         "the track has " + std::to_string(track.mode_count()) +
                             " coefficient column(s) but the model has " + std::to_string(model.mode_count()) +
                             " mode(s); expected `time` + one column per mode [+ `phoneme`]");
  std::vector<Frame> frames = frames_of(track, args.fps);
  if (!args.frames.empty()) {
    const auto [a, b] = parse_range(args.frames, int(frames.size()));
    frames = std::vector<Frame>(frames.begin() + a, frames.begin() + b);
  }
  fps = args.fps;
  if (fps <= 0 && track.frame_count() > 1)  // the track's own rate
    fps = double(track.frame_count() - 1) / (track.times[track.frame_count() - 1] - track.times[0]);
  return frames;
}

void write_exr_frame(const fs::path& path, const dh::FrameImages& images, const Frame& f, const dh::DenseModel& model,
                     double fps, const dh::ExrWriteOptions& options) {
  dh::ExrFrame exr;
  exr.width = images.width;
  exr.height = images.height;
  exr.rgba = images.rgba;
  exr.depth = images.distance;
  exr.normal = images.normal;
  exr.frame_index = f.index;
  exr.time = f.time;
  exr.coefficients = f.alpha;
  exr.coefficient_names = model.mode_names;
  exr.phoneme = f.phoneme;
  exr.fps = fps;
  dh::write_exr(path, exr, options);
}

// Where the frames go while they are written: private folders inside --out and beside the video, moved
// into place (or removed) at the end.
struct Staging {
  fs::path frames, video_frames;
};

// Renders every frame, two in flight (frame i + 1 renders while frame i is converted and written), into
// the staging folders.
void render_frames(const Args& args, const dh::DenseModel& model, const std::vector<Frame>& frames, double fps,
                   const Staging& staging) {
  dh::HeadlessOptions options = renderer_options(args);
  // Normal and distance are only written to EXR; PNG frames and the video need the colour alone.
  options.data_channels = !args.out.empty() && args.format == "exr";
  dh::HeadlessRenderer renderer(model, options);
  dh::ExrWriteOptions exr;
  exr.compression = dh::parse_exr_compression(args.exr_compression);
  // A frame's blocks of scan lines are compressed on OpenEXR's threads while the device renders the next.
  dh::set_exr_thread_count(args.threads);
  const auto start = std::chrono::steady_clock::now();
  int slot = frames.empty() ? -1 : renderer.submit(frames[0].alpha, true);
  for (size_t i = 0; i < frames.size(); ++i) {
    dh::throw_if_interrupted();
    const Frame& f = frames[i];
    const int next = i + 1 < frames.size() ? renderer.submit(frames[i + 1].alpha, true) : -1;
    const dh::FrameImages images = renderer.collect(slot);
    slot = next;
    char name[32];
    if (!args.out.empty()) {
      std::snprintf(name, sizeof name, "frame_%05d.%s", f.index, args.format.c_str());
      if (args.format == "png") dh::write_png(staging.frames / name, dh::srgb8_image(images, false, 0.02f));
      else write_exr_frame(staging.frames / name, images, f, model, fps, exr);
    }
    if (!staging.video_frames.empty()) {
      std::snprintf(name, sizeof name, "frame_%05zu.png", i);
      dh::write_png(staging.video_frames / name, dh::srgb8_image(images, false, 0.02f));
    }
    if (!args.quiet && (i + 1 == frames.size() || (i + 1) % 10 == 0)) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::fprintf(stderr, "render: frame %zu/%zu (%.1f frames/s)\n", i + 1, frames.size(), (i + 1) / s);
    }
  }
  if (renderer.context().validation_enabled()) check_validation(renderer);
}

// ffmpeg (H.264, the audio muxed in) from the staged PNG frames, to a temporary file renamed at the end.
void encode_video(const Args& args, const fs::path& video_frames, size_t frame_count, double fps) {
  const fs::path video = fs::absolute(args.video);
  const fs::path temp = video.parent_path() / (video.stem().string() + ".tmp-" + std::to_string(::getpid()) + ".mp4");
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.6g", fps > 0 ? fps : 30.0);
  std::string command = "ffmpeg -loglevel error -y -framerate " + std::string(rate) + " -i " +
                        quote(video_frames / "frame_%05d.png");
  if (!args.audio.empty()) command += " -i " + quote(args.audio) + " -c:a aac -shortest";
  // yuv420p needs even sizes: pad by one pixel when odd.
  command += " -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v libx264 -pix_fmt yuv420p -movflags +faststart " + quote(temp);
  if (run_ffmpeg(command) != 0) {
    std::error_code ec;
    fs::remove(temp, ec);
    throw dh::Error(args.video + ": ffmpeg failed (command: " + command + ")");
  }
  std::error_code ec;
  if (dh::interrupt_pending()) fs::remove(temp, ec);
  dh::throw_if_interrupted();
  fs::rename(temp, video, ec);
  if (ec) throw dh::Error(args.video + ": cannot write: " + ec.message());
  std::printf("wrote %s (%zu frames at %s frames/s%s)\n", args.video.c_str(), frame_count, rate,
              args.audio.empty() ? "" : ", with audio");
}

int render_track(const Args& args, const dh::DenseModel& model) {
  double fps = 0;
  const std::vector<Frame> frames = frames_to_render(args, model, fps);
  if (!args.video.empty() && run_ffmpeg("ffmpeg -version > /dev/null 2>&1") != 0)
    throw dh::Error("--video: ffmpeg not found (Debian: apt-get install ffmpeg)");

  // Frames are written to a private folder inside --out and moved into place once all are written, and
  // the video's frames to a private folder beside it: both are removed when the run fails or is
  // interrupted (SIGINT, SIGTERM: checked between frames), so an earlier run's output stays as it was.
  const dh::InterruptScope interruptible;
  Staging staging;
  if (!args.out.empty()) {
    prepare_output_folder(args.out);
    staging.frames = fs::path(args.out) / (".densehead-frames-" + std::to_string(::getpid()));
    prepare_output_folder(staging.frames);
  }
  if (!args.video.empty()) {
    const fs::path video = fs::absolute(args.video);
    if (!fs::is_directory(video.parent_path()))
      throw dh::Error(args.video + ": cannot write: folder '" + video.parent_path().string() + "' does not exist");
    staging.video_frames = video.parent_path() / (video.filename().string() + ".frames-" + std::to_string(::getpid()));
    prepare_output_folder(staging.video_frames);
  }
  struct Cleanup {
    std::vector<fs::path> dirs;
    ~Cleanup() {
      std::error_code ec;
      for (const auto& dir : dirs)
        if (!dir.empty()) fs::remove_all(dir, ec);
    }
  } cleanup{{staging.frames, staging.video_frames}};

  render_frames(args, model, frames, fps, staging);
  dh::throw_if_interrupted();
  if (!staging.video_frames.empty()) encode_video(args, staging.video_frames, frames.size(), fps);
  if (!args.out.empty()) {
    move_frames_into_place(staging.frames, args.out);
    std::printf("wrote %zu %s frames to %s (%dx%d, %s camera)\n", frames.size(), args.format.c_str(),
                args.out.c_str(), args.width, args.height, args.camera.c_str());
  }
  return 0;
}

std::function<int()> setup(CLI::App& app) {
  auto args = std::make_shared<Args>();
  app.description(
      "Render a dense model with the Vulkan engine (GPU blending and normals, textured skin shading, 4x MSAA).\n"
      "Frames: EXR (R G B A half linear, Z float = camera distance in mm, N.X N.Y N.Z = camera-space normal;\n"
      "attributes frameIndex, time, coefficients, phoneme) or PNG (sRGB). Track: CSV `time,<one column per\n"
      "mode>[,phoneme]`. --mode-sheet writes mean and mean +- 3 sigma of every mode as one PNG.");
  app.add_option("--model", args->model, "Dense model (model.glb from `densehead build`)")->required();
  app.add_option("--track", args->track, "Coefficient track (CSV)");
  app.add_option("--out", args->out, "Output folder for frame_00000.exr … (created if needed)");
  app.add_option("--format", args->format, "Frame format")->check(CLI::IsMember({"exr", "png"}))->capture_default_str();
  app.add_option("--exr-compression", args->exr_compression,
                 "EXR compression: zip or piz (lossless), dwaa (lossy on colour and normals, Z exact), none")
      ->check(CLI::IsMember({"zip", "piz", "dwaa", "none"}))
      ->capture_default_str();
  app.add_option("--threads", args->threads, "Threads compressing EXR frames (0 = all cores)")
      ->check(dh::kNonNegative)
      ->capture_default_str();
  app.add_option("--width", args->width, "Image width")->check(CLI::Range(16, 16384))->capture_default_str();
  app.add_option("--height", args->height, "Image height")->check(CLI::Range(16, 16384))->capture_default_str();
  app.add_option("--frames", args->frames, "Frame range A:B (B exclusive), e.g. 0:240");
  app.add_option("--fps", args->fps, "Resample the track at F frames/s (linear interpolation)")
      ->check(dh::kPositive);
  app.add_option("--camera", args->camera, "front, three-quarter, profile or mouth (a close-up of the lips)")->capture_default_str();
  app.add_option("--msaa", args->msaa, "Samples per pixel (highest supported <= this)")->check(CLI::Range(1, 64))->capture_default_str();
  app.add_flag("--wireframe", args->wireframe, "Overlay the mesh edges");
  app.add_flag("--markers", args->markers, "Overlay the sparse markers (when the model has a sparse model)");
  app.add_option("--mode-sheet", args->mode_sheet, "Write the mode sheet PNG instead of a track")
      ->check(dh::file_extension(".png"));
  app.add_option("--cell", args->cell, "Mode sheet cell size (pixels)")->check(CLI::Range(32, 2048))->capture_default_str();
  app.add_option("--video", args->video, "Also encode the frames to this MP4 (ffmpeg, H.264)")
      ->check(dh::file_extension(".mp4"));
  app.add_option("--audio", args->audio, "Audio file muxed into the video");
  app.add_flag("--validate", args->validate, "Vulkan validation layer on (also DENSEHEAD_VALIDATION=1); any message fails");
  app.add_flag("-q,--quiet", args->quiet, "No progress on stderr");
  return [args]() {
    check_arguments(*args);
    const fs::path model_path = args->model;
    const dh::DenseModel model = dh::read_dense_model_glb(model_path);
    check_model(model, model_path);
    if (args->mode_sheet.empty()) return render_track(*args, model);
    const fs::path folder = fs::absolute(args->mode_sheet).parent_path();
    if (!fs::is_directory(folder))
      throw dh::Error(args->mode_sheet + ": cannot write: folder '" + folder.string() + "' does not exist");
    write_mode_sheet(model, args->mode_sheet, renderer_options(*args), args->cell, args->quiet);
    return 0;
  };
}

const dh::CommandRegistration registration{{"render", "Render a dense model: frames (EXR/PNG), video, mode sheet", 60, setup}};

}  // namespace
