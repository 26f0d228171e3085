// `densehead demo`: the main job on the bundled sample, as the sequence of subcommands a user would type.
// Each step is printed before it runs, so the demo doubles as a worked example; steps whose subcommand is not
// built into this binary are skipped with a note.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "command.h"
#include "common/error.h"
#include "shell_word.h"

extern char** environ;

namespace dh {
namespace {

namespace fs = std::filesystem;

struct DemoOptions {
  std::string out = "out/demo";
  int seed = 1;
  double render_seconds = 3.0;
};

bool has_command(const std::string& name) {
  for (const Command& command : command_registry())
    if (command.name == name) return true;
  return false;
}

// Runs this very program with `arguments` (a child process, so each step is exactly what a user would run),
// shown first as the command line that runs it when pasted into a shell.
void run_step(const std::vector<std::string>& arguments) {
  std::string shown = "densehead";
  for (const std::string& a : arguments) shown += " " + shell_word(a);
  std::fprintf(stderr, "\n$ %s\n", shown.c_str());
  std::fflush(stderr);

  const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(self.c_str()));
  for (const std::string& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const auto start = std::chrono::steady_clock::now();
  pid_t pid = 0;
  if (posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
    throw Error("demo: cannot start " + self);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error("demo: step failed: " + shown);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "  (%.1f s)\n", seconds);
}

// One French sentence spoken (espeak-ng) and played by the model: say.wav, say.TextGrid, say.csv, and the
// video with its audio, say.mp4.
void speak_sentence(const fs::path& out, const std::string& model) {
  const std::string say = (out / "say").string();
  run_step({"say", "--model", model, "--lang", "fr", "--text", "Bonjour, je suis une tête parlante.", "--out",
            say});
  run_step({"render", "--model", model, "--track", say + ".csv", "--fps", "30", "--width", "640", "--height",
            "360", "--video", say + ".mp4", "--audio", say + ".wav"});
}

int run_demo(const DemoOptions& options) {
  const fs::path out = options.out;
  fs::create_directories(out);
  const std::string sample = (out / "sample").string();
  const std::string markers = (out / "sample" / "markers.c3d").string();
  const std::string sparse = (out / "sparse.json").string();
  const std::string model = (out / "model.glb").string();
  const std::string coefficients = (out / "sparse_coefficients.csv").string();

  std::vector<std::string> skipped;
  run_step({"synth", "--out", sample, "--seed", std::to_string(options.seed)});
  if (has_command("sparse")) {
    run_step({"sparse", "--markers", markers, "--out", sparse, "--coefficients", coefficients});
  } else {
    skipped.push_back("sparse");
  }
  if (has_command("build")) {
    // The sample's truth is known: the reports measure the model against it (report.json `truth`).
    run_step({"build", "--markers", markers, "--scans", sample + "/scans", "--out", model, "--report",
              (out / "report.json").string(), "--report", (out / "report.html").string(), "--truth", sample});
  } else {
    skipped.push_back("build");
  }
  if (has_command("render") && fs::exists(model)) {
    run_step({"render", "--model", model, "--mode-sheet", (out / "modes.png").string()});
    // A few seconds of the capture, replayed through the dense modes: EXR frames for evaluation, an MP4 to
    // watch, and a contact sheet of it (ffmpeg's tile filter over every 15th frame).
    const int frame_count = static_cast<int>(options.render_seconds * 30);
    run_step({"render", "--model", model, "--track", coefficients, "--fps", "30", "--frames",
              "0:" + std::to_string(frame_count), "--width", "640", "--height", "360", "--format", "exr",
              "--out", (out / "frames").string(), "--video", (out / "demo.mp4").string()});
    const std::string sheet = (out / "contact_sheet.png").string();
    const std::string ffmpeg = "ffmpeg -loglevel error -y -i " + shell_word((out / "demo.mp4").string()) +
                               " -vf \"select=not(mod(n\\,15)),scale=320:-1,tile=3x2\" -frames:v 1 " +
                               shell_word(sheet + ".tmp.png") + " && mv " + shell_word(sheet + ".tmp.png") +
                               " " + shell_word(sheet);
    std::fprintf(stderr, "\n$ %s\n", ffmpeg.c_str());
    if (std::system(ffmpeg.c_str()) != 0) throw Error("demo: contact sheet failed: " + ffmpeg);
  } else {
    skipped.push_back("render");
  }
  if (has_command("say") && has_command("render") && fs::exists(model)) speak_sentence(out, model);

  std::printf("\ndemo: done; everything is in %s\n", out.string().c_str());
  std::printf("  sample dataset  %s (see its README)\n", sample.c_str());
  for (const char* name :
       {"sparse.json", "sparse_coefficients.csv", "model.glb", "report.json", "report.html", "modes.png",
        "frames", "demo.mp4", "contact_sheet.png", "say.wav", "say.TextGrid", "say.csv", "say.mp4"})
    if (fs::exists(out / name)) std::printf("  %-15s %s\n", name, (out / name).string().c_str());
  for (const std::string& s : skipped) std::printf("  (step '%s' is not built into this version)\n", s.c_str());
  return 0;
}

std::function<int()> setup_demo(CLI::App& app) {
  auto options = std::make_shared<DemoOptions>();
  app.add_option("--out", options->out, "Output folder")->capture_default_str();
  app.add_option("--seed", options->seed, "Seed of the synthetic sample dataset")->capture_default_str();
  app.add_option("--seconds", options->render_seconds, "Seconds of the capture to render (30 frames/s)")
      ->check(CLI::Range(0.1, 60.0))
      ->capture_default_str();
  app.footer(
      "Runs the whole pipeline on the bundled sample: synth (sample dataset from the ICT face and a Live "
      "Link\n"
      "capture) -> sparse (speech modes) -> build (dense model.glb + report) -> render (EXR frames, mode "
      "sheet)\n"
      "-> say (one French sentence: WAV, TextGrid, track) -> render (say.mp4 with its audio).");
  return [options] { return run_demo(*options); };
}

const CommandRegistration registration{{"demo", "Run the whole pipeline on the bundled sample", 0, setup_demo}};

}  // namespace
}  // namespace dh
