// EXR frames: exactly the channels and attributes documented in formats/exr_io.h, checked by our reader and
// by the OpenEXR / OpenImageIO command-line tools.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "common/error.h"
#include "engine_test_support.h"
#include "formats/exr_io.h"

using namespace dh;
namespace fs = std::filesystem;

namespace {

std::string run(const std::string& command, int* status = nullptr) {
  std::string out;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::array<char, 4096> buffer;
  while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) out.append(buffer.data(), n);
  const int rc = pclose(pipe);
  if (status) *status = rc;
  return out;
}

fs::path output_dir() {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "engine_exr";
  fs::create_directories(dir);
  return dir;
}

ExrFrame rendered_frame() {
  const DenseModel model = test::make_test_face(24, 30);
  HeadlessRenderer renderer(model, test::test_render_options(48, 32));
  const std::vector<float> alpha = {0.25f, -0.5f, 1.0f};
  FrameImages f = renderer.render(alpha);
  ExrFrame e;
  e.width = f.width;
  e.height = f.height;
  e.rgba = std::move(f.rgba);
  e.depth = std::move(f.distance);
  e.normal = std::move(f.normal);
  e.frame_index = 17;
  e.time = 17.0 / 120.0;
  e.coefficients = alpha;
  e.coefficient_names = model.mode_names;
  e.phoneme = "AA";
  e.fps = 120.0;
  return e;
}

}  // namespace

TEST_CASE("EXR frame: channels and values and attributes round-trip through our reader") {
  test::ValidationGuard guard;
  const ExrFrame written = rendered_frame();
  guard.check();
  const fs::path path = output_dir() / "frame_00017.exr";
  write_exr(path, written);
  const ExrFrame read = read_exr(path);
  CHECK(read.channels == std::vector<std::string>{"A", "B", "G", "N.X", "N.Y", "N.Z", "R", "Z"});
  REQUIRE(read.width == 48);
  REQUIRE(read.height == 32);
  // Half precision: relative error ≤ 2^-11; Z is float: exact (inf included).
  auto max_rel = [](const std::vector<float>& a, const std::vector<float>& b) {
    double worst = 0;
    for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(double(a[i]) - b[i]) / (1.0 + std::abs(b[i])));
    return worst;
  };
  CHECK(max_rel(read.rgba, written.rgba) < 1e-3);
  CHECK(max_rel(read.normal, written.normal) < 1e-3);
  REQUIRE(read.depth.size() == written.depth.size());
  size_t z_mismatch = 0, finite = 0;
  for (size_t i = 0; i < written.depth.size(); ++i) {
    z_mismatch += !(read.depth[i] == written.depth[i]);
    finite += std::isfinite(written.depth[i]);
  }
  CHECK(z_mismatch == 0);
  CHECK(finite > 0);  // the frame does show the face
  CHECK(read.frame_index == 17);
  CHECK(read.time == doctest::Approx(17.0 / 120.0));
  CHECK(read.coefficients == written.coefficients);
  CHECK(read.coefficient_names == written.coefficient_names);
  CHECK(read.phoneme == "AA");
  CHECK(read.fps == doctest::Approx(120.0));
  // No temporary left beside the frame.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(output_dir())) files += entry.path().filename().string().find(".tmp") != std::string::npos;
  CHECK(files == 0);
}

TEST_CASE("EXR frame: exrheader and oiiotool see the channels and ZIP and the attributes") {
  const ExrFrame written = rendered_frame();
  const fs::path path = output_dir() / "frame_tools.exr";
  write_exr(path, written);

  int status = 0;
  const std::string header = run("exrheader '" + path.string() + "'", &status);
  INFO(header);
  REQUIRE(status == 0);
  CHECK(header.find("zip") != std::string::npos);
  for (const char* channel : {"R, 16-bit floating-point", "G, 16-bit floating-point", "B, 16-bit floating-point",
                              "A, 16-bit floating-point", "Z, 32-bit floating-point", "N.X, 16-bit floating-point",
                              "N.Y, 16-bit floating-point", "N.Z, 16-bit floating-point"})
    CHECK(header.find(channel) != std::string::npos);
  for (const char* attribute : {"frameIndex (type int): 17", "time (type double)", "coefficients (type floatvector)",
                                "phoneme (type string): \"AA\"", "framesPerSecond (type rational)",
                                "normalSpace (type string)", "zMeaning (type string)"})
    CHECK(header.find(attribute) != std::string::npos);

  const std::string info = run("oiiotool --info -v '" + path.string() + "'", &status);
  INFO(info);
  REQUIRE(status == 0);
  CHECK(info.find("48 x   32, 8 channel") != std::string::npos);
  CHECK(info.find("channel list: R (half), G (half), B (half), A (half), Z (float), N.X (half), N.Y (half), "
                  "N.Z (half)") != std::string::npos);
  CHECK(info.find("coefficients: 0.25, -0.5, 1") != std::string::npos);
  CHECK(info.find("compression: \"zip\"") != std::string::npos);
  CHECK(info.find("frameIndex: 17") != std::string::npos);
  CHECK(info.find("phoneme: \"AA\"") != std::string::npos);
}

TEST_CASE("EXR compressions: PIZ and none lossless like ZIP, DWAA lossy on the half channels only, exrheader names each") {
  const ExrFrame written = rendered_frame();
  const fs::path zip_path = output_dir() / "frame_zip.exr";
  write_exr(zip_path, written);
  const ExrFrame zip = read_exr(zip_path);
  for (const auto& [name, expected] : std::vector<std::pair<std::string, std::string>>{
           {"none", "none"}, {"piz", "piz"}, {"dwaa", "dwa, small scanline blocks"}}) {
    INFO(name);
    ExrWriteOptions options;
    options.compression = parse_exr_compression(name);
    const fs::path path = output_dir() / ("frame_" + name + ".exr");
    write_exr(path, written, options);
    const ExrFrame read = read_exr(path);
    // Z (float) is exact in every mode; the half channels (R G B A, N) too, except under DWAA (lossy DCT:
    // measured 0.016 on colour and 0.007 on the normals here).
    CHECK(read.depth.size() == zip.depth.size());
    CHECK(std::equal(read.depth.begin(), read.depth.end(), zip.depth.begin(),
                     [](float a, float b) { return a == b || (std::isinf(a) && std::isinf(b)); }));
    auto worst = [](const std::vector<float>& a, const std::vector<float>& b) {
      double w = a.size() == b.size() ? 0.0 : 1e9;
      for (size_t i = 0; i < a.size() && i < b.size(); ++i) w = std::max(w, double(std::abs(a[i] - b[i])));
      return w;
    };
    if (name == "dwaa") {
      CHECK(worst(read.rgba, zip.rgba) < 0.05);
      CHECK(worst(read.normal, zip.normal) < 0.03);
    } else {
      CHECK(worst(read.rgba, zip.rgba) == 0.0);
      CHECK(worst(read.normal, zip.normal) == 0.0);
    }
    int status = 0;
    const std::string header = run("exrheader '" + path.string() + "'", &status);
    REQUIRE(status == 0);
    CHECK(header.find("compression (type compression): " + expected) != std::string::npos);
  }
  CHECK_THROWS_WITH_AS(parse_exr_compression("lzw"), doctest::Contains("expected none, zip, piz or dwaa"), dh::Error);
}

TEST_CASE("EXR errors name the file and an unwritable folder leaves nothing behind") {
  const ExrFrame written = rendered_frame();
  const fs::path missing = output_dir() / "no_such_folder" / "frame_00000.exr";
  CHECK_THROWS_WITH_AS(write_exr(missing, written), doctest::Contains("no_such_folder"), dh::Error);
  CHECK_FALSE(fs::exists(missing.parent_path()));
  const fs::path garbage = output_dir() / "garbage.exr";
  {
    FILE* f = std::fopen(garbage.c_str(), "wb");
    std::fputs("not an exr", f);
    std::fclose(f);
  }
  CHECK_THROWS_WITH_AS(read_exr(garbage), doctest::Contains("garbage.exr"), dh::Error);
}
