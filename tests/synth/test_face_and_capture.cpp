// The face basis asset and the Live Link capture: loading, the ARKit -> ICT mapping, 120 Hz resampling.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "synth/capture_track.h"
#include "synth/face_basis.h"
#include "synth_test_util.h"

using namespace dh;

TEST_CASE("face basis: the bundled ICT face area with its mouth shapes, in mm") {
  const FaceBasis face = load_face_basis(test::assets_dir() / "ict-face" / "ict_face_basis.bin");
  CHECK(face.vertex_count() == 9409);
  CHECK(face.triangle_count() == 2 * 9230);  // every ICT face is a quad
  CHECK(face.shape_count() == 18);
  CHECK(face.shape_index("jawOpen") >= 0);
  CHECK(face.shape_index("mouthSmile_L") >= 0);
  CHECK(face.shape_index("browDown_L") == -1);
  // mm: the face is ~18 cm wide; jawOpen moves the chin by centimetres.
  const float width = face.neutral.col(0).maxCoeff() - face.neutral.col(0).minCoeff();
  CHECK(width == doctest::Approx(183.9).epsilon(0.01));
  CHECK(face.deltas[face.shape_index("jawOpen")].rowwise().norm().maxCoeff() > 20.0f);
  // Corner UVs in [0, 1].
  CHECK(face.corner_uvs.minCoeff() >= 0.0f);
  CHECK(face.corner_uvs.maxCoeff() <= 1.0f);
  // deformed() is the linear blend.
  std::vector<float> w(face.shape_count(), 0.0f);
  w[face.shape_index("jawOpen")] = 0.5f;
  const RowMatrixX3f x = face.deformed(w);
  CHECK((x - face.neutral - 0.5f * face.deltas[face.shape_index("jawOpen")]).cwiseAbs().maxCoeff() < 1e-5f);
}

TEST_CASE("face basis: write/load round trip and bad files are refused with a message") {
  const FaceBasis face = load_face_basis(test::assets_dir() / "ict-face" / "ict_face_basis.bin");
  const auto dir = test::output_dir("face_basis");
  write_face_basis(dir / "copy.bin", face);
  CHECK(read_file_bytes(dir / "copy.bin") == read_file_bytes(test::assets_dir() / "ict-face" / "ict_face_basis.bin"));

  std::string bytes = read_file_bytes(dir / "copy.bin");
  write_file_atomic(dir / "truncated.bin", std::string_view(bytes).substr(0, bytes.size() - 100));
  CHECK_THROWS_WITH_AS(load_face_basis(dir / "truncated.bin"), doctest::Contains("truncated.bin: at byte 8"), Error);
  std::string bad = bytes;
  bad[0] = 'X';
  write_file_atomic(dir / "magic.bin", bad);
  CHECK_THROWS_WITH_AS(load_face_basis(dir / "magic.bin"), doctest::Contains("wrong magic"), Error);
  bad = bytes;
  const std::size_t tri_at = 24 + 32 * 18 + 12 * 9409;
  bad[tri_at + 3] = 0x7f;  // first triangle index huge
  write_file_atomic(dir / "index.bin", bad);
  CHECK_THROWS_WITH_AS(load_face_basis(dir / "index.bin"), doctest::Contains("out of range"), Error);
  CHECK_THROWS_AS(load_face_basis(dir / "missing.bin"), Error);
}

TEST_CASE("capture: ARKit names map to ICT shapes") {
  CHECK(arkit_name("mouthSmile_L") == "MouthSmileLeft");
  CHECK(arkit_name("mouthPress_R") == "MouthPressRight");
  CHECK(arkit_name("jawOpen") == "JawOpen");
  CHECK(arkit_name("mouthRollLower") == "MouthRollLower");
}

TEST_CASE("capture: the bundled Live Link CSV, empty rows bridged, resampled smoothly to 120 Hz") {
  const FaceBasis face = load_face_basis(test::assets_dir() / "ict-face" / "ict_face_basis.bin");
  const LiveLinkCapture cap = read_live_link_csv(test::assets_dir() / "livelink" / "apfel.csv", face.shape_names);
  CHECK(cap.times.size() == 1926);
  CHECK(cap.empty_rows == 35);  // rows with BlendShapeCount 0 and no fields
  CHECK(cap.unmatched_shapes.empty());
  CHECK(cap.times.back() == doctest::Approx(64.22).epsilon(0.001));
  CHECK(cap.head.cwiseAbs().maxCoeff() == 0.0f);  // the captures carry no head rotation: it is synthesized

  const CaptureTrack track = resample_capture(cap, {});
  CHECK(track.frame_count() == static_cast<int>(std::floor(cap.times.back() * 120)) + 1);
  CHECK(track.weights.allFinite());
  CHECK(track.weights.minCoeff() >= 0.0f);
  CHECK(track.weights.maxCoeff() <= 1.0f);
  // The spline passes through the samples: a sample time that falls on a 120 Hz frame.
  const int jaw = face.shape_index("jawOpen");
  int checked = 0;
  for (std::size_t r = 0; r < cap.times.size(); ++r) {
    const double f = cap.times[r] * 120.0;
    if (std::isfinite(cap.weights(r, jaw)) && std::abs(f - std::round(f)) < 1e-6) {
      CHECK(track.weights(static_cast<int>(std::round(f)), jaw) == doctest::Approx(cap.weights(r, jaw)).epsilon(1e-4));
      ++checked;
    }
  }
  CHECK(checked >= 3);  // the 30 fps timecodes rarely fall exactly on a 120 Hz frame
  // Smooth: no frame-to-frame jump bigger than what the 30 fps samples show.
  double max_sample_step = 0, max_frame_step = 0;
  for (std::size_t r = 1; r < cap.times.size(); ++r)
    if (std::isfinite(cap.weights(r, jaw)) && std::isfinite(cap.weights(r - 1, jaw)))
      max_sample_step = std::max<double>(max_sample_step, std::abs(cap.weights(r, jaw) - cap.weights(r - 1, jaw)));
  for (int t = 1; t < track.frame_count(); ++t)
    max_frame_step = std::max<double>(max_frame_step, std::abs(track.weights(t, jaw) - track.weights(t - 1, jaw)));
  CHECK(max_frame_step < 0.6 * max_sample_step);

  // --repeat and --frames extend it continuously (ping-pong).
  const CaptureTrack twice = resample_capture(cap, {120.0, 2, 0});
  CHECK(twice.frame_count() == 2 * track.frame_count());
  const int T = track.frame_count();
  CHECK((twice.weights.row(T) - twice.weights.row(T - 1)).cwiseAbs().maxCoeff() < 0.05f);
  const CaptureTrack cut = resample_capture(cap, {120.0, 1, 500});
  CHECK(cut.frame_count() == 500);
  CHECK((cut.weights - track.weights.topRows(500)).cwiseAbs().maxCoeff() == 0.0f);
}

TEST_CASE("capture: bad CSV input names the file and line") {
  const auto dir = test::output_dir("capture_bad");
  const std::vector<std::string> shapes{"jawOpen", "mouthClose"};
  write_file_atomic(dir / "nonumber.csv",
                    "Timecode,BlendShapeCount,JawOpen,MouthClose\n"
                    "12:00:00:00.000,2,0.1,0.2\n"
                    "12:00:00:02.000,2,abc,0.2\n");
  CHECK_THROWS_WITH_AS(read_live_link_csv(dir / "nonumber.csv", shapes),
                       doctest::Contains("nonumber.csv: at line 3: column JawOpen: expected a number, found 'abc'"), Error);
  write_file_atomic(dir / "notime.csv", "Frame,JawOpen\n1,0.1\n");
  CHECK_THROWS_WITH_AS(read_live_link_csv(dir / "notime.csv", shapes), doctest::Contains("Timecode"), Error);
  write_file_atomic(dir / "back.csv",
                    "Timecode,JawOpen\n12:00:00:02.000,0.1\n12:00:00:01.000,0.2\n");
  CHECK_THROWS_WITH_AS(read_live_link_csv(dir / "back.csv", shapes),
                       doctest::Contains("at line 3: Timecode does not increase"), Error);
  write_file_atomic(dir / "nomouth.csv", "Timecode,EyeBlinkLeft\n12:00:00:02.000,0.1\n");
  CHECK_THROWS_WITH_AS(read_live_link_csv(dir / "nomouth.csv", shapes), doctest::Contains("no ARKit mouth column"), Error);
  // A last row cut short while the file was written (4 of 23 fields in a real one).
  write_file_atomic(dir / "cut.csv",
                    "Timecode,BlendShapeCount,JawOpen,MouthClose\n"
                    "12:00:00:00.000,2,0.1,0.2\n"
                    "12:00:00:02.000,2,0.1\n");
  CHECK_THROWS_WITH_AS(read_live_link_csv(dir / "cut.csv", shapes),
                       doctest::Contains("cut.csv: at line 3: expected 4 fields as the header has, got 3"),
                       Error);
  // Empty fields are missing values, bridged by the spline.
  write_file_atomic(dir / "gaps.csv",
                    "Timecode,BlendShapeCount,JawOpen,MouthClose\n"
                    "12:00:00:00.000,2,0.0,0.2\n"
                    "12:00:00:02.000,2,,0.2\n"
                    "12:00:00:04.000,0\n"
                    "12:00:00:06.000,2,0.3,0.2\n");
  const LiveLinkCapture gaps = read_live_link_csv(dir / "gaps.csv", shapes);
  CHECK(gaps.empty_rows == 1);
  CHECK(std::isnan(gaps.weights(1, 0)));
  const CaptureTrack t = resample_capture(gaps, {});
  CHECK(t.frame_count() == 25);  // frames counted at 30 Hz here (they never reach 30): 0.2 s
  CHECK(t.weights.allFinite());
  CHECK(t.weights(24, 0) == doctest::Approx(0.3));
  CHECK(t.weights(6, 0) > 0.05f);
  CHECK(t.weights(6, 0) < 0.25f);
}
