// The viseme scans: re-tessellated (no correspondence with the ICT face or between scans), own scanner
// coordinates, noise, holes, texture; truth locations exact.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <set>

#include "synth/face_geometry.h"
#include "synth/scan_synthesis.h"
#include "synth/skin_texture.h"
#include "synth_test_util.h"

using namespace dh;
using namespace dh::synth;

namespace {

struct Fixture {
  FaceBasis face = load_face_basis(test::assets_dir() / "ict-face" / "ict_face_basis.bin");
  MarkerLayout layout = make_marker_layout(face);
  std::vector<SynthScan> scans;
  Fixture() {
    ScanOptions options;
    options.seed = 1;
    for (const auto& v : sample_visemes())
      if (v.label == "a" || v.label == "u" || v.label == "neutral")
        scans.push_back(synthesize_scan(face, layout, v, options, Eigen::Vector4f(1, 1, 0, 0)));
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

}  // namespace

TEST_CASE("scans: 15 visemes with the paper's labels, each a blend of ICT shapes") {
  const auto& f = fixture();
  std::vector<std::string> labels;
  for (const auto& v : sample_visemes()) labels.push_back(v.label);
  CHECK(labels == std::vector<std::string>{"a", "e", "E", "i", "o", "O", "u", "y", "2", "9", "f", "s", "S", "m", "neutral"});
  for (const auto& v : sample_visemes()) {
    const auto w = viseme_weights(v, f.face);
    CHECK(w.size() == 18);
    if (v.label == "neutral") CHECK(*std::max_element(w.begin(), w.end()) == 0.0f);
    else CHECK(*std::max_element(w.begin(), w.end()) > 0.2f);
  }
  // /a/ opens the jaw most; /u/ puckers.
  const auto a = viseme_weights(sample_visemes()[0], f.face), u = viseme_weights(sample_visemes()[6], f.face);
  CHECK(a[f.face.shape_index("jawOpen")] > 0.5f);
  CHECK(u[f.face.shape_index("mouthPucker")] > 0.7f);
}

TEST_CASE("scans: re-tessellated, not in correspondence with the face or with each other") {
  const auto& f = fixture();
  std::set<int> counts;
  for (const auto& s : f.scans) {
    const int V = s.mesh.vertex_count();
    MESSAGE(s.label << ": " << V << " vertices, " << s.mesh.triangle_count() << " triangles, " << s.splits << " splits, " << s.holes << " holes, " << s.folded << " folded");
    CHECK(s.folded == 0);
    CHECK(V >= 10000);
    CHECK(V <= 15000);
    counts.insert(V);
    // No scan vertex at an ICT vertex (true positions, on the deformed face of the scan's weights).
    const RowMatrixX3f X = f.face.deformed(s.weights);
    const test::PointGrid ict(X, 1.0);
    int coincide = 0;
    double median_gap = 0;
    std::vector<double> gaps;
    for (int v = 0; v < V; ++v) {
      const double d = ict.nearest(s.true_positions.row(v).transpose().cast<double>());
      coincide += d < 0.02;
      gaps.push_back(std::min(d, 10.0));
    }
    std::nth_element(gaps.begin(), gaps.begin() + V / 2, gaps.end());
    median_gap = gaps[V / 2];
    MESSAGE("  vertices within 0.02 mm of an ICT vertex: " << coincide << ", median distance " << median_gap << " mm");
    CHECK(coincide < V / 500);
    CHECK(median_gap > 0.3);
    // The same with the scan as delivered (noise, after undoing its rigid transform).
    RowMatrixX3f head(V, 3);
    for (int v = 0; v < V; ++v)
      head.row(v) = (s.rotation.transpose() * (s.mesh.positions.row(v).transpose().cast<double>() - s.translation))
                        .cast<float>()
                        .transpose();
    int coincide_noisy = 0;
    for (int v = 0; v < V; ++v) coincide_noisy += ict.nearest(head.row(v).transpose().cast<double>()) < 0.01;
    CHECK(coincide_noisy < V / 1000 + 1);
    // Vertex i is not ICT vertex i (the order is shuffled too).
    int same_index = 0;
    for (int v = 0; v < std::min(V, f.face.vertex_count()); ++v)
      same_index += (head.row(v) - X.row(v)).norm() < 1.0f;
    CHECK(same_index < V / 100);
  }
  CHECK(counts.size() == f.scans.size());  // different vertex counts
  // Between scans: locations on the neutral face do not coincide.
  for (std::size_t i = 0; i < f.scans.size(); ++i)
    for (std::size_t j = i + 1; j < f.scans.size(); ++j) {
      auto neutral_points = [&](const SynthScan& s) {
        RowMatrixX3f p(s.mesh.vertex_count(), 3);
        for (int v = 0; v < s.mesh.vertex_count(); ++v)
          p.row(v) = f.face.surface_point(f.face.neutral, s.location_triangles[v], s.location_barycentrics.row(v).transpose()).transpose();
        return p;
      };
      const RowMatrixX3f pi = neutral_points(f.scans[i]), pj = neutral_points(f.scans[j]);
      const test::PointGrid grid(pj, 1.0);
      int coincide = 0;
      for (int v = 0; v < pi.rows(); ++v) coincide += grid.nearest(pi.row(v).transpose().cast<double>()) < 0.02;
      MESSAGE(f.scans[i].label << " vs " << f.scans[j].label << ": " << coincide << " vertices within 0.02 mm");
      CHECK(coincide < pi.rows() / 200);
    }
}

TEST_CASE("scans: truth locations, rigid transform, noise ~0.3 mm, holes away from the lips") {
  const auto& f = fixture();
  double se = 0;
  long n = 0;
  for (const auto& s : f.scans) {
    const int V = s.mesh.vertex_count();
    CHECK((s.rotation * s.rotation.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    CHECK(s.rotation.determinant() == doctest::Approx(1.0));
    CHECK(s.translation.norm() <= 500.0);
    const RowMatrixX3f X = f.face.deformed(s.weights);
    for (int v = 0; v < V; ++v) {
      const Eigen::Vector3f b = s.location_barycentrics.row(v).transpose();
      CHECK(b.minCoeff() >= -1e-6f);
      CHECK(std::abs(b.sum() - 1.0f) < 1e-5f);
      const Eigen::Vector3f p = f.face.surface_point(X, s.location_triangles[v], b);
      if ((p - s.true_positions.row(v).transpose()).norm() > 1e-4f) FAIL("true position off its location");
      const Eigen::Vector3d head = s.rotation.transpose() * (s.mesh.positions.row(v).transpose().cast<double>() - s.translation);
      se += (head - p.cast<double>()).squaredNorm();
      n += 3;
    }
    // Normals and UVs for every vertex.
    CHECK(s.mesh.normals.rows() == V);
    CHECK(s.mesh.uvs.rows() == V);
    CHECK(s.mesh.triangles.maxCoeff() < V);
    CHECK(s.mesh.triangles.minCoeff() >= 0);
    // Holes: more boundary loops than the ICT face has, and none near the lips.
    const auto ict_loops = boundary_loops(f.face.triangles, f.face.vertex_count()).size();
    const auto loops = boundary_loops(s.mesh.triangles, V);
    CHECK(loops.size() >= ict_loops + 1);
    const RowMatrixX3f& tp = s.true_positions;
    const test::PointGrid grid(tp, 3.0);
    for (int m : f.layout.lip_markers()) {
      const Eigen::Vector3f lip = f.face.surface_point(X, f.layout.triangles[m], f.layout.barycentrics.row(m).transpose());
      CHECK(grid.nearest(lip.cast<double>()) < 2.5);
    }
  }
  const double rms = std::sqrt(se / n);
  MESSAGE("scan noise RMS per axis " << rms << " mm");
  CHECK(rms == doctest::Approx(0.3).epsilon(0.05));
}

TEST_CASE("scans in metres: the same scan, its positions x 0.001, the unit recorded") {
  const auto& f = fixture();
  ScanOptions options;
  options.seed = 1;
  options.units_per_mm = 0.001;
  const VisemeSpec* a = nullptr;
  for (const auto& v : sample_visemes()) if (v.label == "a") a = &v;
  REQUIRE(a != nullptr);
  const SynthScan metres = synthesize_scan(f.face, f.layout, *a, options, Eigen::Vector4f(1, 1, 0, 0));
  const SynthScan& mm = f.scans.front();  // the fixture's /a/, same seed
  REQUIRE(mm.label == "a");
  CHECK(metres.units_per_mm == 0.001);
  CHECK(mm.units_per_mm == 1.0);
  REQUIRE(metres.mesh.vertex_count() == mm.mesh.vertex_count());
  CHECK((metres.rotation - mm.rotation).norm() == 0);
  CHECK((metres.translation - mm.translation).norm() == 0);
  const double off = (metres.mesh.positions.cast<double>() * 1000.0 - mm.mesh.positions.cast<double>()).cwiseAbs().maxCoeff();
  CHECK(off < 1e-3);  // mm: float rounding of positions ~0.5 m from the scanner's origin
  // Normals are computed from the float positions: in metres their rounding shows (measured 4e-4).
  CHECK((metres.mesh.normals - mm.mesh.normals).cwiseAbs().maxCoeff() < 2e-3f);
}

TEST_CASE("texture: skin with redder lips and white painted markers at the markers' UVs") {
  const auto& f = fixture();
  SkinTextureOptions options;
  options.size = 512;
  const SkinTexture tex = make_skin_texture(f.face, f.layout, options);
  CHECK(tex.image.width == 512);
  CHECK(tex.image.channels == 3);
  auto texel = [&](const Eigen::Vector2f& uv) {
    const int x = std::clamp(static_cast<int>((uv.x() * tex.uv_transform[0] + tex.uv_transform[2]) * 512), 0, 511);
    const int y = std::clamp(static_cast<int>((uv.y() * tex.uv_transform[1] + tex.uv_transform[3]) * 512), 0, 511);
    const std::uint8_t* p = &tex.image.pixels[(static_cast<std::size_t>(y) * 512 + x) * 3];
    return Eigen::Vector3i(p[0], p[1], p[2]);
  };
  int white = 0;
  for (int m = 0; m < f.layout.marker_count(); ++m) {
    const Eigen::Vector3i c = texel(f.face.surface_uv(f.layout.triangles[m], f.layout.barycentrics.row(m).transpose()));
    white += c.minCoeff() > 230;
  }
  CHECK(white >= f.layout.marker_count() * 9 / 10);
  // A point of the lips between markers is red, a cheek point is skin.
  // The middle of the upper lip, between the outer (landmark 51) and inner (62) contour markers: red.
  const auto& lips = ict_lip_landmarks();
  const Eigen::Vector3d mid = 0.5 * (f.face.neutral.row(lips.upper_outer[3]) + f.face.neutral.row(lips.inner_upper_mid))
                                        .transpose()
                                        .cast<double>();
  const SurfaceLocation at = closest_location(f.face.neutral, f.face.triangles, mid);
  const Eigen::Vector3i lip_colour = texel(f.face.surface_uv(at.triangle, at.bary));
  MESSAGE("lip texel " << lip_colour.transpose());
  CHECK(lip_colour[0] > lip_colour[1] + 40);
}
