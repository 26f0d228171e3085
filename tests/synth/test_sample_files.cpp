// The written dataset: every file loads back as written (C3D, TRC, PLY, PNG, truth), same seed -> same
// bytes, the command line works and rejects bad options.
#include <doctest/doctest.h>

#include <cstdlib>
#include <map>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/marker_io.h"
#include "formats/mesh_io.h"
#include "synth/sample_truth.h"
#include "synth_test_util.h"

using namespace dh;
namespace fs = std::filesystem;

namespace {

std::map<std::string, std::string> folder_bytes(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = read_file_bytes(e.path());
  return files;
}

int run(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string("\"") + DENSEHEAD_BINARY + "\" " + args + " > \"" + log.string() + "\" 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("sample files: everything written loads back as written") {
  SynthOptions o = test::short_options(600, true);
  const SampleDataset d = synthesize_sample(o);
  const fs::path dir = test::output_dir("roundtrip");
  write_sample(dir, d);
  const int T = d.markers.frame_count(), N = d.markers.marker_count();

  // Markers: C3D (float) and TRC.
  for (const char* name : {"markers.c3d", "markers.trc"}) {
    CAPTURE(name);
    const MarkerSequence m = read_markers(dir / name);
    REQUIRE(m.frame_count() == T);
    REQUIRE(m.marker_count() == N);
    CHECK(m.labels == d.markers.labels);
    CHECK(m.rate_hz == doctest::Approx(120.0));
    CHECK((m.observed.array() == d.markers.observed.array()).all());
    CHECK((m.positions - d.markers.positions).cwiseAbs().maxCoeff() < 1e-3f);
  }
  const C3dInfo info = inspect_c3d(dir / "markers.c3d");
  CHECK(info.header_points == N);
  CHECK(info.frames == T);
  CHECK(info.header_rate == doctest::Approx(120.0f));
  CHECK(info.units == "mm");
  REQUIRE(info.find("POINT", "LABELS") != nullptr);
  CHECK(info.find("POINT", "LABELS")->strings.front() == d.markers.labels.front());

  // Scans: PLY with normals, UVs and the texture PNG beside it.
  REQUIRE(d.scans.size() == 15);
  for (const auto& s : d.scans) {
    CAPTURE(s.label);
    const Mesh m = read_ply(dir / "scans" / (s.label + ".ply"));
    REQUIRE(m.vertex_count() == s.mesh.vertex_count());
    CHECK((m.positions - s.mesh.positions).cwiseAbs().maxCoeff() == 0.0f);
    CHECK((m.triangles.array() == s.mesh.triangles.array()).all());
    REQUIRE(m.normals.rows() == m.vertex_count());
    CHECK((m.normals - s.mesh.normals).cwiseAbs().maxCoeff() < 1e-6f);
    REQUIRE(m.uvs.rows() == m.vertex_count());
    CHECK((m.uvs - s.mesh.uvs).cwiseAbs().maxCoeff() < 1e-6f);
    CHECK(m.texture_name == s.label + ".png");
    CHECK(m.texture.width == d.texture.image.width);
    CHECK(m.texture.pixels == d.texture.image.pixels);
  }
  const Image png = read_image(dir / "scans" / "a.png");
  CHECK(png.pixels == d.texture.image.pixels);

  // Truth.
  const SampleTruth truth = load_sample_truth(dir);
  CHECK(truth.seed == o.seed);
  CHECK(truth.capture == "apfel");
  CHECK(truth.frame_count() == T);
  CHECK(truth.labels == d.layout.labels);
  CHECK(truth.marker_triangles == d.layout.triangles);
  CHECK((truth.marker_barycentrics - d.layout.barycentrics).cwiseAbs().maxCoeff() < 1e-6f);
  CHECK((truth.positions_head - d.markers_head).cwiseAbs().maxCoeff() == 0.0f);
  CHECK((truth.positions_capture - d.markers_capture).cwiseAbs().maxCoeff() == 0.0f);
  CHECK((truth.observed.array() == d.markers.observed.array()).all());
  CHECK((truth.weights - d.track.weights).cwiseAbs().maxCoeff() == 0.0f);
  CHECK(truth.lip_markers().size() == 45);
  CHECK(truth.marker_noise_mm == 0.2);
  for (int t = 0; t < T; t += 50) {
    CHECK((truth.head_rotation[t] - d.head.rotation[t]).norm() == 0.0);
    CHECK((truth.head_translation[t] - d.head.translation[t]).norm() == 0.0);
  }
  REQUIRE(truth.scans.size() == d.scans.size());
  for (std::size_t i = 0; i < d.scans.size(); ++i) {
    const ScanTruth& st = truth.scans[i];
    const SynthScan& s = d.scans[i];
    CHECK(st.label == s.label);
    CHECK(st.weights == s.weights);
    CHECK((st.rotation - s.rotation).norm() < 1e-15);
    CHECK((st.translation - s.translation).norm() < 1e-12);
    CHECK(st.location_triangles == s.location_triangles);
    CHECK((st.location_barycentrics - s.location_barycentrics).cwiseAbs().maxCoeff() == 0.0f);
    CHECK((st.true_positions - s.true_positions).cwiseAbs().maxCoeff() == 0.0f);
    CHECK(fs::exists(st.file));
  }
  // The documented formula gives the truth: markers from the dense frame, and dense frame in the capture frame.
  for (int t = 0; t < T; t += 97) {
    const RowMatrixX3f X = truth.dense_frame(t);
    for (int i = 0; i < N; i += 11) {
      const Eigen::Vector3f p = truth.face.surface_point(X, truth.marker_triangles[i], truth.marker_barycentrics.row(i).transpose());
      CHECK((p - truth.positions_head.block<1, 3>(t, 3 * i).transpose()).norm() < 1e-3f);
      const Eigen::Vector3d c = truth.head_rotation[t] * p.cast<double>() + truth.head_translation[t];
      CHECK((c.cast<float>() - truth.positions_capture.block<1, 3>(t, 3 * i).transpose()).norm() < 1e-3f);
    }
  }
  // Noise measured from the files against the truth.
  const MarkerSequence c3d = read_c3d(dir / "markers.c3d");
  double se = 0;
  long n = 0;
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < N; ++i)
      if (c3d.observed(t, i)) {
        se += (c3d.position(t, i) - truth.positions_capture.block<1, 3>(t, 3 * i).transpose()).squaredNorm();
        n += 3;
      }
  MESSAGE("marker noise from markers.c3d: " << std::sqrt(se / n) << " mm per axis");
  CHECK(std::sqrt(se / n) == doctest::Approx(0.2).epsilon(0.05));
  se = 0;
  n = 0;
  for (const ScanTruth& st : truth.scans) {
    const Mesh m = read_ply(st.file);
    for (int v = 0; v < m.vertex_count(); ++v) {
      const Eigen::Vector3d head = st.rotation.transpose() * (m.positions.row(v).transpose().cast<double>() - st.translation);
      se += (head - st.true_positions.row(v).transpose().cast<double>()).squaredNorm();
      n += 3;
    }
  }
  MESSAGE("scan noise from scans/*.ply: " << std::sqrt(se / n) << " mm per axis");
  CHECK(std::sqrt(se / n) == doctest::Approx(0.3).epsilon(0.05));
  CHECK(read_file_bytes(dir / "README").find("always seen") != std::string::npos);
}

TEST_CASE("sample files: bad truth is refused with a message naming the file") {
  const SampleDataset d = synthesize_sample(test::short_options(50));
  const fs::path dir = test::output_dir("badtruth");
  write_sample(dir, d);
  CHECK_NOTHROW(load_sample_truth(dir));
  const std::string weights = read_file_bytes(dir / "truth" / "weights.bin");
  write_file_atomic(dir / "truth" / "weights.bin", std::string_view(weights).substr(0, weights.size() - 4));
  CHECK_THROWS_WITH_AS(load_sample_truth(dir), doctest::Contains("weights.bin"), Error);
  write_file_atomic(dir / "truth" / "truth.json", std::string_view("{\"format\": 3"));
  CHECK_THROWS_WITH_AS(load_sample_truth(dir), doctest::Contains("truth.json"), Error);
  CHECK_THROWS_AS(load_sample_truth(dir / "nothing"), Error);
}

TEST_CASE("densehead synth: same seed -> byte-identical files, another seed differs") {
  const fs::path base = test::output_dir("determinism");
  const std::string common = " --frames 300 --texture-size 64 -q --assets \"" + test::assets_dir().string() + "\"";
  REQUIRE(run("synth --out \"" + (base / "a").string() + "\" --seed 5" + common, base / "a.log") == 0);
  REQUIRE(run("synth --out \"" + (base / "b").string() + "\" --seed 5" + common, base / "b.log") == 0);
  REQUIRE(run("synth --out \"" + (base / "c").string() + "\" --seed 6" + common, base / "c.log") == 0);
  const auto a = folder_bytes(base / "a"), b = folder_bytes(base / "b"), c = folder_bytes(base / "c");
  CHECK(a.size() >= 15 * 2 + 3 + 8);
  CHECK(a.count("markers.c3d") == 1);
  CHECK(a.count("scans/neutral.ply") == 1);
  CHECK(a.count("truth/truth.json") == 1);
  for (const auto& [name, bytes] : a) {
    CAPTURE(name);
    REQUIRE(b.count(name) == 1);
    CHECK(bytes == b.at(name));
  }
  CHECK(a.size() == b.size());
  CHECK(a.at("markers.c3d") != c.at("markers.c3d"));
  CHECK(a.at("scans/a.ply") != c.at("scans/a.ply"));
  // The marker layout is the talker's paint: the same for every seed.
  CHECK(load_sample_truth(base / "a").marker_barycentrics == load_sample_truth(base / "c").marker_barycentrics);
}

TEST_CASE("densehead synth: bad options fail with a clear message and write nothing") {
  const fs::path base = test::output_dir("badoptions");
  CHECK(run("synth --out \"" + (base / "x").string() + "\" --capture nosuch.csv -q", base / "1.log") == 1);
  CHECK(read_file_bytes(base / "1.log").find("nosuch.csv") != std::string::npos);
  CHECK_FALSE(fs::exists(base / "x"));
  write_file_atomic(base / "bad.csv", std::string_view("Timecode,JawOpen\n12:00:00:00.000,oops\n"));
  CHECK(run("synth --out \"" + (base / "y").string() + "\" --capture \"" + (base / "bad.csv").string() + "\" -q",
            base / "2.log") == 1);
  CHECK(read_file_bytes(base / "2.log").find("bad.csv: at line 2") != std::string::npos);
  CHECK_FALSE(fs::exists(base / "y"));
  CHECK(run("synth --out \"" + (base / "z").string() + "\" --repeat 2 --frames 10", base / "3.log") != 0);
  CHECK(run("synth --help", base / "4.log") == 0);
  CHECK(read_file_bytes(base / "4.log").find("--capture") != std::string::npos);
}

TEST_CASE("densehead synth: the unseen-lips set-up through the command line (issue 17)") {
  const fs::path base = test::output_dir("unseen_lips");
  const std::string out = (base / "s").string();
  REQUIRE(run("synth --out \"" + out + "\" --frames 120 --no-scans -q --lip-markers spread --head-markers 5 "
              "--head-placement forehead --weld-lips 1.5 --assets \"" + test::assets_dir().string() + "\"",
              base / "1.log") == 0);
  const MarkerSequence seq = read_markers(base / "s" / "markers.c3d");
  int head = 0, lips = 0, contour = 0;
  for (const auto& label : seq.labels) {
    head += label.rfind("HEAD", 0) == 0;
    lips += label.rfind("LIP", 0) == 0;
    contour += label.rfind("LIP_", 0) == 0;  // the contour layout's LIP_UO / LIP_LO / LIP_UI / LIP_LI
  }
  CHECK(head == 5);
  CHECK(lips == 45);
  CHECK(contour == 0);
  CHECK(read_file_bytes(base / "s" / "README").find("forehead only") != std::string::npos);
  // A value outside the choices is refused before anything is written.
  CHECK(run("synth --out \"" + (base / "x").string() + "\" --lip-markers everywhere -q", base / "2.log") != 0);
  CHECK(read_file_bytes(base / "2.log").find("--lip-markers") != std::string::npos);
  CHECK_FALSE(fs::exists(base / "x"));
}
