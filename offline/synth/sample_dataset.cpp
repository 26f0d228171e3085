#include "synth/sample_dataset.h"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/format.h"
#include "common/parallel_for.h"
#include "common/timing.h"
#include "formats/marker_io.h"
#include "formats/mesh_io.h"
#include "synth/random.h"
#include "synth/sample_truth.h"

namespace dh {

namespace fs = std::filesystem;

namespace {

void say(const SynthOptions& options, const std::string& line) {
  if (options.progress) options.progress(line);
}

}  // namespace

fs::path capture_path(const SynthOptions& options) {
  if (options.capture == "apfel" || options.capture == "facial") {
    const fs::path p = options.assets_dir / "livelink" / (options.capture + ".csv");
    if (!fs::exists(p))
      throw Error(p.string() + ": the bundled capture '" + options.capture +
                  "' is not in the assets folder " + options.assets_dir.string());
    return p;
  }
  const fs::path p(options.capture);
  if (!fs::exists(p))
    throw Error("capture '" + options.capture + "': neither a bundled capture (apfel, facial) nor a file");
  return p;
}

namespace {

// The markers: their truth in the head frame and in the capture frame, then occlusion and noise (one draw
// per entry, seen or not, so the streams stay stable).
void synthesize_markers(const SynthOptions& options, SampleDataset& d) {
  const int T = d.track.frame_count(), N = d.layout.marker_count();
  d.markers_head = d.layout.positions(d.track.weights);
  d.markers_capture.resize(T, 3 * N);
  for (int t = 0; t < T; ++t) {
    const Eigen::Matrix3f R = d.head.rotation[t].cast<float>();
    const Eigen::Vector3f tr = d.head.translation[t].cast<float>();
    for (int i = 0; i < N; ++i)
      d.markers_capture.block<1, 3>(t, 3 * i) =
          (R * d.markers_head.block<1, 3>(t, 3 * i).transpose() + tr).transpose();
  }
  OcclusionOptions occlusion_options;
  occlusion_options.seed = options.seed;
  d.occlusion = simulate_occlusion(d.layout, d.track, d.head, occlusion_options);
  d.markers = MarkerSequence::with_size(T, d.layout.labels, options.rate_hz);
  d.markers.observed = d.occlusion.observed;
  Rng noise(options.seed, "marker noise");
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < N; ++i)
      for (int k = 0; k < 3; ++k) {
        const double e = options.marker_noise_mm * noise.normal();  // drawn for every entry: stable streams
        if (d.markers.observed(t, i))
          d.markers.positions(t, 3 * i + k) = static_cast<float>(d.markers_capture(t, 3 * i + k) + e);
      }
}

// The skin texture and the 15 viseme scans (in parallel). Returns their vertex counts, for the progress line.
std::string synthesize_scans(const SynthOptions& options, SampleDataset& d) {
  SkinTextureOptions texture_options;
  texture_options.size = options.texture_size;
  texture_options.seed = options.seed;
  d.texture = make_skin_texture(d.face, d.layout, texture_options);
  ScanOptions scan_options;
  scan_options.seed = options.seed;
  scan_options.noise_mm = options.scan_noise_mm;
  scan_options.weld_lips_mm = options.weld_lips_mm;
  scan_options.units_per_mm = options.scan_units_per_mm;
  const auto& visemes = sample_visemes();
  d.scans.resize(visemes.size());
  parallel_for(static_cast<int>(visemes.size()), options.threads, [&](int i) {
    d.scans[i] = synthesize_scan(d.face, d.layout, visemes[i], scan_options, d.texture.uv_transform);
  });
  for (const VisemeSpec& v : visemes) d.scan_descriptions.push_back(v.description);
  std::string counts;
  for (const auto& s : d.scans) {
    if (!counts.empty()) counts += ' ';
    counts += std::to_string(s.mesh.vertex_count());
  }
  return counts;
}

}  // namespace

SampleDataset synthesize_sample(const SynthOptions& options) {
  if (!(options.marker_noise_mm >= 0) || !(options.scan_noise_mm >= 0)) throw Error("noise must be >= 0");
  if (options.texture_size < 16 || options.texture_size > 8192) throw Error("texture size must be in [16, 8192]");
  SampleDataset d;
  d.options = options;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return format("%.2f s", seconds_since(start)); };

  if (!(options.face_scale > 0) || !(options.head_motion_speed > 0) || !(options.head_motion_scale >= 0) ||
      !(options.scan_units_per_mm > 0))
    throw Error("face scale, scan units and head motion speed must be > 0, head motion scale >= 0");
  d.face = load_face_basis(options.assets_dir / "ict-face" / "ict_face_basis.bin");
  if (options.face_scale != 1.0) {
    const float s = static_cast<float>(options.face_scale);
    d.face.neutral *= s;
    for (RowMatrixX3f& delta : d.face.deltas) delta *= s;
  }
  d.layout = make_marker_layout(d.face, options.layout);
  say(options, "face: " + std::to_string(d.face.vertex_count()) + " vertices, " +
                   std::to_string(d.face.shape_count()) + " shapes; " + std::to_string(d.layout.marker_count()) +
                   " markers (" + std::to_string(d.layout.lip_markers().size()) + " on the lips, " +
                   std::to_string(d.layout.head_markers().size()) + " HEAD) [" + elapsed() + "]");

  const fs::path csv = capture_path(options);
  const LiveLinkCapture capture = read_live_link_csv(csv, d.face.shape_names);
  d.capture_name = capture.name;
  d.track = resample_capture(capture, {options.rate_hz, options.repeat, options.frames});
  HeadMotionOptions head_options;
  head_options.seed = options.seed;
  head_options.speed = options.head_motion_speed;
  head_options.yaw_rms_deg *= options.head_motion_scale;
  head_options.pitch_rms_deg *= options.head_motion_scale;
  head_options.roll_rms_deg *= options.head_motion_scale;
  head_options.translation_rms_mm *= options.head_motion_scale;
  d.head = synthesize_head_motion(d.track, head_options);
  const int T = d.track.frame_count(), N = d.layout.marker_count();
  say(options,
      "capture " + capture.name + ": " + std::to_string(capture.times.size()) + " rows (" +
          std::to_string(capture.empty_rows) + " empty), " + format("%.1f s", d.track.source_duration_s) +
          " -> " + std::to_string(T) + " frames at " + format("%g Hz", options.rate_hz) + "; head motion " +
          (d.head.from_capture ? "from the capture" : "synthesized (the capture's head angles are all 0)") +
          " [" + elapsed() + "]");

  synthesize_markers(options, d);
  say(options,
      "markers: " + std::to_string(T) + " × " + std::to_string(N) + ", " +
          format("%.1f %% of entries missing", 100.0 * (1.0 - d.occlusion.observed.cast<double>().mean())) +
          " [" + elapsed() + "]");

  if (options.scans) {
    const std::string counts = synthesize_scans(options, d);
    say(options, std::to_string(d.scans.size()) + " scans, vertices: " + counts + " [" + elapsed() + "]");
  }
  d.stats = measure_statistics(d);
  return d;
}

namespace {

// The markers' visibility: the shares of always, partly (70–95 %), rarely (< 50 %) and otherwise seen
// markers, the missing entries and the lips' share of them, and how the lip markers' absence follows the
// mouth's closure (mean correlation).
void measure_visibility(const SampleDataset& d, const std::vector<int>& lips, SampleStatistics& s) {
  const int T = d.markers.frame_count(), N = d.markers.marker_count();
  std::vector<char> is_lip_marker(N, 0);
  for (int i : lips) is_lip_marker[i] = 1;
  double missing = 0, lip_missing = 0, corr_sum = 0;
  int corr_n = 0;
  const Eigen::VectorXd& mouth = d.occlusion.mouth_closure;
  for (int i = 0; i < N && T > 0; ++i) {
    const int seen = d.markers.observed.col(i).cast<int>().sum();
    const double rate = static_cast<double>(seen) / T;
    if (seen == T)
      s.always_fraction += 1;
    else if (rate >= 0.70 && rate <= 0.95)
      s.partly_fraction += 1;
    else if (rate < 0.5)
      s.rarely_fraction += 1;
    else
      s.other_fraction += 1;
    missing += T - seen;
    if (is_lip_marker[i]) lip_missing += T - seen;
    if (is_lip_marker[i] && seen < T) {
      const Eigen::VectorXd m = (1.0 - d.markers.observed.col(i).cast<double>().array()).matrix();
      const Eigen::VectorXd a = m.array() - m.mean(), b = mouth.array() - mouth.mean();
      const double denom = std::sqrt(a.squaredNorm() * b.squaredNorm());
      if (denom > 0) {
        corr_sum += a.dot(b) / denom;
        ++corr_n;
      }
    }
  }
  if (N > 0) {
    s.always_fraction /= N;
    s.partly_fraction /= N;
    s.rarely_fraction /= N;
    s.other_fraction /= N;
  }
  s.missing_fraction = T * N > 0 ? missing / (static_cast<double>(T) * N) : 0;
  s.lip_share_of_missing = missing > 0 ? lip_missing / missing : 0;
  s.mouth_correlation = corr_n > 0 ? corr_sum / corr_n : 0;
}

// RMS of the capture's marker noise (observed positions against the noise-free ones), mm per axis.
double marker_noise_rms(const SampleDataset& d) {
  const int T = d.markers.frame_count(), N = d.markers.marker_count();
  double se = 0;
  long count = 0;
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < N; ++i)
      if (d.markers.observed(t, i))
        for (int k = 0; k < 3; ++k) {
          const double e = d.markers.positions(t, 3 * i + k) - d.markers_capture(t, 3 * i + k);
          se += e * e;
          ++count;
        }
  return count > 0 ? std::sqrt(se / count) : 0;
}

  // What the marker noise alone costs a rigid fit to the HEAD markers, per frame: rotation covariance
  // σ² J⁻¹ with J = Σ_i ([p_i]×)ᵀ [p_i]× over the centred markers (linearised Procrustes).
double head_rotation_noise_deg(const SampleDataset& d) {
  const auto head = d.layout.head_markers();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : head)
    c += d.layout.neutral.row(i).cast<double>().transpose() / static_cast<double>(head.size());
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  for (int i : head) {
    const Eigen::Vector3d p = d.layout.neutral.row(i).cast<double>().transpose() - c;
    J += p.squaredNorm() * Eigen::Matrix3d::Identity() - p * p.transpose();
  }
  if (head.size() < 3 || !(std::abs(J.determinant()) > 1e-9)) return 0;
  return d.options.marker_noise_mm * std::sqrt(J.inverse().trace()) * 180.0 / 3.14159265358979323846;
}

// RMS of the scans' noise (vertices in the head frame against their true locations), mm per axis; and the
// scans' vertex counts.
double scan_noise_rms(const SampleDataset& d, std::vector<int>& vertex_counts) {
  double se = 0;
  long count = 0;
  for (const auto& scan : d.scans) {
    vertex_counts.push_back(scan.mesh.vertex_count());
    for (int v = 0; v < scan.mesh.vertex_count(); ++v) {
      const Eigen::Vector3d in_mm = scan.mesh.positions.row(v).cast<double>().transpose() / scan.units_per_mm;
      const Eigen::Vector3d head = scan.rotation.transpose() * (in_mm - scan.translation);
      se += (head - scan.true_positions.row(v).cast<double>().transpose()).squaredNorm();
      count += 3;
    }
  }
  return count > 0 ? std::sqrt(se / count) : 0;
}

}  // namespace

SampleStatistics measure_statistics(const SampleDataset& d) {
  SampleStatistics s;
  const int T = d.markers.frame_count(), N = d.markers.marker_count();
  s.frames = T;
  s.markers = N;
  const std::vector<int> lips = d.layout.lip_markers();
  s.lip_markers = static_cast<int>(lips.size());
  s.head_markers = static_cast<int>(d.layout.head_markers().size());
  measure_visibility(d, lips, s);
  s.marker_noise_rms_mm = marker_noise_rms(d);
  for (int i : d.layout.head_markers())
    for (int t = 0; t < T; ++t)
      s.head_marker_max_motion_mm =
          std::max<double>(s.head_marker_max_motion_mm,
                           (d.markers_head.block<1, 3>(t, 3 * i) - d.layout.neutral.row(i)).norm());
  s.head_rotation_noise_deg = head_rotation_noise_deg(d);
  s.head_max_angle_deg = d.head.max_angle_deg;
  s.head_max_translation_mm = d.head.max_translation_mm;
  s.scan_noise_rms_mm = scan_noise_rms(d, s.scan_vertex_counts);
  return s;
}

// What the marker labels mean, for the README (the layout options decide which set there is).
std::string marker_label_description(const MarkerLayoutOptions& o) {
  char lips[320], rest[160];
  if (o.lip_placement == LipPlacement::Contour)
    std::snprintf(lips, sizeof lips,
                  "LIP_UO01-%02d / LIP_LO01-%02d (upper / lower outer lip\n"
                  "              contour, left to right), LIP_UI01-%02d / LIP_LI01-%02d (inner contours), ",
                  o.upper_outer, o.lower_outer, o.upper_inner, o.lower_inner);
  else
    std::snprintf(lips, sizeof lips,
                  "LIP01-%02d (spread over the lips' most moving skin at points\n"
                  "              inside triangles, upper lip first, left to right; none on a contour), ",
                  o.upper_outer + o.lower_outer + o.upper_inner + o.lower_inner);
  std::snprintf(rest, sizeof rest, "FACE001-%03d,\n              HEAD01-%02d (rigid: %s; use them to undo head motion).",
                o.face, o.head, o.head_placement == HeadPlacement::Spread ? "forehead, temples, nose bridge" : "forehead only");
  return std::string(lips) + rest;
}

// Longer than 80 lines on purpose: the text of the dataset's README.md, one line of it per line here.
std::string sample_readme(const SampleDataset& d) {
  const SampleStatistics& s = d.stats;
  const int T = s.frames, N = s.markers, S = d.face.shape_count();
  std::ostringstream o;
  o << "densehead sample dataset\n"
       "========================\n\n"
       "Made by `densehead synth` (seed "
    << d.options.seed << ", capture " << d.capture_name << ", " << T << " frames at " << d.options.rate_hz
    << " Hz = " << format("%.1f", T / d.options.rate_hz)
    << " s).\n"
       "The same seed and options give byte-identical files.\n\n"
       "Ground truth: the ICT-FaceKit face area (neutral + "
    << S
    << " mouth shapes, MIT, USC ICT) driven by a real Live Link\n"
       "Face capture (MIT, A. Donciu-Julin), resampled from ~30 fps to the marker rate by a cubic Hermite\n"
       "(Catmull-Rom) spline per weight, bridging the capture's empty rows. Units: mm everywhere\n"
       "(ICT cm x 10). Head frame = ICT coordinates (x: ICT's left/right, y up, z out of the face).\n"
    << (d.options.face_scale != 1.0 ? "The face is scaled by " + format("%g", d.options.face_scale) + " about the head frame's origin.\n" : std::string())
    << (d.options.scan_units_per_mm != 1.0 ? "The scans are written in units of " + format("%g", 1 / d.options.scan_units_per_mm) + " mm (build them with --scale).\n" : std::string())
    << (d.options.head_motion_speed != 1.0 || d.options.head_motion_scale != 1.0
            ? "Head motion: frequencies x " + format("%g", d.options.head_motion_speed) + ", amplitude x " +
                  format("%g", d.options.head_motion_scale) + ".\n"
            : std::string())
    << "\n"
       "Files\n"
       "-----\n"
       "markers.c3d   "
    << N << " markers x " << T
    << " frames, float storage, POINT:UNITS mm, missing = residual -1.\n"
       "markers.trc   the same markers, OpenSim TRC (missing = empty fields).\n"
       "              The markers are what a stereo system would deliver: capture frame (head motion\n"
       "              applied), Gaussian noise sigma = "
    << d.options.marker_noise_mm
    << " mm per axis on every observed coordinate, and the\n"
       "              paper's occlusions. Labels: "
    << marker_label_description(d.options.layout) << "\n";
  if (!d.scans.empty()) {
    o << "scans/<label>.ply + <label>.png\n"
         "              "
      << d.scans.size()
      << " static scans of sustained sounds (binary PLY: positions, normals, per-vertex UVs,\n"
         "              comment TextureFile). Each is re-tessellated (no vertex corresponds to an ICT\n"
         "              vertex or to another scan's), in its own scanner coordinates (random rotation,\n"
         "              translation up to 0.5 m), with Gaussian noise sigma = "
      << d.options.scan_noise_mm
      << " mm per axis and a few small\n"
         "              holes away from the lips. Texture: procedural skin, redder lips, darker brows,\n"
         "              painted white markers.\n";
    if (d.options.weld_lips_mm > 0)
      o << "              Touching lips are welded into one surface (where the mouth opening's edges come\n"
           "              within " << d.options.weld_lips_mm << " mm of each other), as a scanner sees closed lips.\n";
    for (std::size_t i = 0; i < d.scans.size(); ++i)
      o << "                " << d.scans[i].label << std::string(8 - std::min<std::size_t>(7, d.scans[i].label.size()), ' ')
        << d.scans[i].mesh.vertex_count() << " vertices, " << d.scans[i].mesh.triangle_count() << " triangles, "
        << d.scans[i].holes << " holes" << (d.scans[i].welded ? ", lips welded" : "") << ": " << d.scan_descriptions[i]
        << "\n";
  }
  o << "truth/        the ground truth (format below).\n"
       "README        this file.\n\n"
       "Truth (truth/truth.json is the index; arrays are raw little-endian, C order)\n"
       "---------------------------------------------------------------------------\n"
       "face_basis.bin                   ICT face: neutral, triangles, corner UVs, "
    << S
    << " shape deltas (mm)\n"
       "marker_positions_head.bin        float32 [T, N, 3] noise-free markers, head frame\n"
       "marker_positions_capture.bin     float32 [T, N, 3] noise-free markers, capture frame\n"
       "observed.bin                     uint8   [T, N]    1 = marker present in markers.c3d/.trc\n"
       "weights.bin                      float32 [T, S]    ICT shape weights per frame\n"
       "head_rotation.bin                float64 [T, 3, 3] R_t, head_translation.bin float64 [T, 3] t_t:\n"
       "                                 capture = R_t * head + t_t\n"
       "scans/<label>_triangles.bin      int32   [V]       true surface location of each scan vertex:\n"
       "scans/<label>_barycentrics.bin   float32 [V, 3]    ICT triangle + barycentrics\n"
       "scans/<label>_true_positions.bin float32 [V, 3]    noise-free scan vertex, head frame\n"
       "truth.json: labels, marker regions, triangles, barycentrics, occlusion buckets, per scan its\n"
       "weights, rotation, translation and units_per_mm (scan = s * (R * head + t); s = 1 unless the\n"
       "scans are written in other units), noise levels, statistics.\n\n"
       "Ground-truth dense face of frame t (head frame):\n"
       "    X_t = neutral + sum_k weights[t, k] * delta_k\n"
       "a surface location (f, b) on it: sum_j b_j * X_t[triangles[f, j]]; capture frame: R_t X_t + t_t.\n"
       "A scan vertex with location (f, b): R_scan * (its point on X(scan weights)) + t_scan, plus noise.\n"
       "C++: dh::load_sample_truth(DIR) (offline/synth/sample_truth.h).\n"
       "A model aligned to the HEAD markers of frame r lives in that frame's capture coordinates, i.e. it is\n"
       "the head frame moved by (R_r, t_r); compose with it when comparing fitted transforms to the truth.\n\n"
       "Sources and licences: ICT-FaceKit face (MIT, (c) 2020 USC Institute for Creative Technologies) and\n"
       "Live Link Face captures (MIT, (c) 2021 Alexandre Donciu-Julin); everything here is derived from them\n"
       "(see assets/ATTRIBUTION.md in the densehead sources).\n\n"
       "Measured statistics\n"
       "-------------------\n";
  o << "markers: " << N << " (" << s.lip_markers << " on the lips, " << s.head_markers << " HEAD)\n";
  o << "always seen:            " << format("%.1f %%", 100 * s.always_fraction)
    << " of the markers (paper: 77 %)\n";
  o << "seen in 70-95 % frames: " << format("%.1f %%", 100 * s.partly_fraction) << " (paper: 17 %)\n";
  o << "seen in < 50 % frames:  " << format("%.1f %%", 100 * s.rarely_fraction)
    << " (paper: 6 %, mostly lips)\n";
  o << "other rates:            " << format("%.1f %%", 100 * s.other_fraction) << "\n";
  o << "missing entries:        " << format("%.2f %%", 100 * s.missing_fraction) << ", of which "
    << format("%.1f %%", 100 * s.lip_share_of_missing) << " on lip markers\n";
  o << "correlation of a lip marker's missing with the mouth state (closed + pressed + rounded): "
    << format("%.2f", s.mouth_correlation) << " (mean over lip markers that go missing)\n";
  o << "marker noise RMS per axis: " << format("%.3f mm", s.marker_noise_rms_mm) << "\n";
  o << "head motion: "
    << (d.head.from_capture ? "from the capture" : "synthesized (capture head angles are 0)") << ", up to "
    << format("%.1f deg", s.head_max_angle_deg) << " and " << format("%.1f mm", s.head_max_translation_mm)
    << "; HEAD markers move at most " << format("%.3f mm", s.head_marker_max_motion_mm)
    << " in the head frame\n";
  o << "rigid fit to the HEAD markers: the marker noise alone gives a per-frame rotation error of about "
    << format("%.3f deg", s.head_rotation_noise_deg) << " RMS (less on averages over frames)\n";
  if (!d.scans.empty()) {
    int lo = *std::min_element(s.scan_vertex_counts.begin(), s.scan_vertex_counts.end());
    int hi = *std::max_element(s.scan_vertex_counts.begin(), s.scan_vertex_counts.end());
    o << "scan vertices: " << lo << " - " << hi
      << "; scan noise RMS per axis: " << format("%.3f mm", s.scan_noise_rms_mm) << "\n";
  }
  return o.str();
}

void write_sample(const fs::path& dir, const SampleDataset& d) {
  std::error_code ec;
  fs::create_directories(dir / "truth" / "scans", ec);
  if (!d.scans.empty()) fs::create_directories(dir / "scans", ec);
  if (ec || !fs::is_directory(dir / "truth"))
    throw Error(dir.string() + ": cannot create the output folder: " + ec.message());
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return format("%.2f s", seconds_since(start)); };
  // Tasks: 0 markers.c3d, 1 markers.trc, 2 truth/, 3… one scan each (PLY + its texture PNG).
  const int tasks = 3 + static_cast<int>(d.scans.size());
  parallel_for(tasks, d.options.threads, [&](int i) {
    if (i == 0) {
      write_c3d(dir / "markers.c3d", d.markers);
    } else if (i == 1) {
      write_trc(dir / "markers.trc", d.markers);
    } else if (i == 2) {
      write_sample_truth(dir, d);
    } else {
      const SynthScan& scan = d.scans[i - 3];
      Mesh mesh = scan.mesh;
      mesh.texture = d.texture.image;
      mesh.texture_name = scan.label + ".png";
      write_ply(dir / "scans" / (scan.label + ".ply"), mesh);
    }
  });
  // The README goes last: a folder with a README is complete.
  write_file_atomic(dir / "README", sample_readme(d));
  say(d.options, "wrote markers.c3d, markers.trc, " + std::string(d.scans.empty() ? "" : "scans/, ") +
                     "truth/, README [" + elapsed() + "]");
}

}  // namespace dh
