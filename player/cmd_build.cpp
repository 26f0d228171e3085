// densehead build: the whole offline stage (paper §3 + §4): sparse modes from the marker capture, the
// sparse model fitted to every viseme scan, physically matched visemes by the affine normal transfer,
// dense modes by least squares, written as model.glb (glTF 2.0 binary) with optional reports.
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "dense/build_model.h"
#include "dense/build_report.h"
#include "formats/dense_model_io.h"
#include "formats/marker_io.h"

namespace {

std::function<int()> setup(CLI::App& app) {
  struct Args {
    std::string markers, scans, out, reference = "a", triangulation, rigid = "^HEAD";
    std::vector<std::string> reports;
    int modes = 7, threads = 2;
    bool scale = false, quiet = false, no_loo = false;
  };
  auto args = std::make_shared<Args>();
  app.description(
      "The whole offline stage: sparse speech modes of the marker capture (paper §3), the sparse model fitted\n"
      "to every viseme scan by ICP from any pose (§4.2), physically matched visemes by the affine normal\n"
      "transfer onto the --reference scan (§4.2, Fig. 3), dense mean and modes by least squares (§4.1, eq. 3).\n"
      "Writes MODEL.glb (glTF 2.0: the dense mean, one morph target per mode, the viseme table and the sparse\n"
      "model in extras). Nothing is written when any stage fails.");
  app.add_option("--markers", args->markers, "Marker sequence (.c3d, .trc or .csv)")->required();
  app.add_option("--scans", args->scans, "Folder of viseme scans (<label>.ply/.obj/.glb; label = file stem)")
      ->required();
  app.add_option("--out", args->out, "Output model (.glb, written atomically)")->required();
  app.add_option("--modes", args->modes, "Number of modes q")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--reference", args->reference, "Label of the reference scan (its mesh becomes the model's)")
      ->capture_default_str();
  app.add_option("--report", args->reports, "Report file(s): .json (all diagnostics) and/or .html (plots)");
  app.add_option("--triangulation", args->triangulation,
                 "Sparse triangulation file (3 marker labels or 0-based indices per line) instead of Delaunay");
  app.add_flag("--scale", args->scale, "Also fit a uniform scale per scan (scanner units other than mm)");
  app.add_option("--rigid-markers", args->rigid, "Regular expression for the rigid head markers")
      ->capture_default_str();
  app.add_option("--threads", args->threads,
                 "Worker threads (0 = all cores; the result does not depend on it)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--no-leave-one-out", args->no_loo, "Skip the leave-one-viseme-out errors");
  app.add_flag("-q,--quiet", args->quiet, "No progress on stderr");
  return [args]() {
    const auto start = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    auto progress = [args](const std::string& line) {
      if (!args->quiet) std::fprintf(stderr, "build: %s\n", line.c_str());
    };
    // Refuse what would fail at the end before doing the work: report names, output folders.
    std::vector<std::string> outputs{args->out};
    for (const auto& r : args->reports) {
      const std::string ext = std::filesystem::path(r).extension().string();
      if (ext != ".json" && ext != ".html")
        throw dh::Error("--report " + r + ": expected a .json or .html file name");
      outputs.push_back(r);
    }
    for (const auto& o : outputs) {
      const std::filesystem::path parent = std::filesystem::absolute(o).parent_path();
      std::error_code ec;
      if (!std::filesystem::is_directory(parent, ec))
        throw dh::file_error(o, "", "cannot be written: the folder " + parent.string() + " does not exist");
      // A folder where no file can be created (read-only, no permission) fails now, not after the work.
      const std::filesystem::path probe = parent / (".densehead-probe-" + std::to_string(::getpid()));
      std::FILE* f = std::fopen(probe.c_str(), "wb");
      if (!f)
        throw dh::file_error(o, "",
                             "cannot be written: no file can be created in the folder " + parent.string() +
                                 " (" + std::strerror(errno) + ")");
      std::fclose(f);
      std::filesystem::remove(probe, ec);
    }
    progress("reading " + args->markers);
    auto t0 = std::chrono::steady_clock::now();
    const dh::MarkerSequence markers = dh::read_markers(args->markers);
    progress("reading scans in " + args->scans);
    const std::vector<dh::LabelledScan> scans = dh::read_scan_folder(args->scans);
    const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    {
      char buf[160];
      std::snprintf(buf, sizeof buf, "read %d frames x %d markers and %zu scans (%.3f s)", markers.frame_count(),
                    markers.marker_count(), scans.size(), read_s);
      progress(buf);
    }

    dh::BuildOptions options;
    // The front views' pictures only go into an HTML report; the openings are measured in any case.
    for (const auto& r : args->reports) options.mouth_opening_images |= std::filesystem::path(r).extension() == ".html";
    options.sparse.modes = args->modes;
    options.sparse.rigid_pattern = args->rigid;
    options.sparse.threads = args->threads;
    options.reference = args->reference;
    options.triangulation_file = args->triangulation;
    options.fit.estimate_scale = args->scale;
    options.leave_one_out = !args->no_loo;
    options.threads = args->threads;
    options.progress = progress;
    dh::BuildResult result = dh::build_dense_model(markers, scans, options);
    result.timings.insert(result.timings.begin(), {"read inputs", read_s});

    // Every output goes to a temporary beside its final name and is renamed only once all are complete,
    // so a failure anywhere (the build, the model, a report) leaves none of them behind.
    std::vector<std::unique_ptr<dh::AtomicFile>> files;
    t0 = std::chrono::steady_clock::now();
    files.push_back(std::make_unique<dh::AtomicFile>(args->out));
    dh::write_dense_model_glb(files.back()->temp_path(), result.model);
    const double write_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    result.timings.push_back({"write model", write_s});
    result.timings.push_back({"end to end", elapsed()});
    for (const auto& r : args->reports) {
      files.push_back(std::make_unique<dh::AtomicFile>(r));
      if (std::filesystem::path(r).extension() == ".json")
        dh::write_file_atomic(files.back()->temp_path(), dh::build_report_json(result).dump(1) + "\n");
      else
        dh::write_file_atomic(files.back()->temp_path(), dh::build_report_html(result));
    }
    for (auto& f : files) f->commit();
    progress("wrote " + args->out + (args->reports.empty() ? "" : " and the report(s)"));
    std::printf("wrote %s: %d vertices, %d triangles, %d morph targets (%.2f s)\n", args->out.c_str(),
                result.model.vertex_count(), result.model.mean.triangle_count(), result.model.mode_count(), elapsed());
    std::fputs(dh::build_summary(result).c_str(), stdout);
    for (const auto& w : result.warnings) std::fprintf(stderr, "build: warning: %s\n", w.c_str());
    return 0;
  };
}

const dh::CommandRegistration registration{
    {"build", "Dense model from markers + scans (sparse modes, ICP, transfer, densify) -> model.glb", 30, setup}};

}  // namespace
