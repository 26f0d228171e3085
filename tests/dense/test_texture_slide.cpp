// The texture slide (offline/dense/texture_slide.h) on a sheet of skin seen by two scans that share nothing
// but the skin: each has its own triangulation, its own UV atlas (the viewer's is turned and scaled against
// the reference's) and its own texture image painted from the same albedo of the skin's material points, and
// the viewer's sheet is stretched, sheared and moved. Entries put a known distance off their true places
// along the skin must come back to them; a skin without colour, or a scan without texture, leaves them alone.
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "common/error.h"
#include "dense/closest_point.h"
#include "dense/texture_slide.h"

using namespace dh;

namespace {

// The skin's colour at material point m (mm): a few incommensurate waves and some freckles, in 0..1.
double albedo(const Eigen::Vector2d& m) {
  double c = 0.5 + 0.12 * std::sin(2.1 * m.x() + 0.7) * std::sin(1.7 * m.y()) +
             0.08 * std::sin(0.9 * m.x() - 1.3 * m.y() + 2.0) + 0.05 * std::sin(3.3 * m.x() + 2.9 * m.y());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> at(-14, 14);
  for (int k = 0; k < 120; ++k) {
    const Eigen::Vector2d f(at(rng), at(rng));
    c -= 0.2 * std::exp(-(m - f).squaredNorm() / (2 * 0.5 * 0.5));
  }
  return std::clamp(c, 0.0, 1.0);
}

// A scan of the sheet: material points on a grid (spacing mm, offset), placed by `place` and mapped into
// UV by uv = uv_map · m + uv_offset; its texture (size²) painted from the albedo through that map.
struct SheetScan {
  RowMatrixX3f positions;
  RowMatrixX3i triangles;
  RowMatrixX2f uvs, corner_uvs;
  Image texture;
  std::vector<Eigen::Vector2d> material;
};

template <class Place>
SheetScan sheet_scan(double spacing, double offset, const Eigen::Matrix2d& uv_map,
                     const Eigen::Vector2d& uv_offset, int size, Place place, bool coloured = true) {
  SheetScan s;
  const int n = static_cast<int>(std::floor(28.0 / spacing)) + 1;
  s.positions.resize(n * n, 3);
  s.uvs.resize(n * n, 2);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d m(-14 + offset + i * spacing, -14 + offset + j * spacing);
      s.material.push_back(m);
      s.positions.row(i * n + j) = place(m).template cast<float>().transpose();
      s.uvs.row(i * n + j) = (uv_map * m + uv_offset).cast<float>().transpose();
    }
  s.triangles.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const int a = i * n + j, b = (i + 1) * n + j, c = (i + 1) * n + j + 1, d = i * n + j + 1;
      s.triangles.row(f++) << a, b, c;
      s.triangles.row(f++) << a, c, d;
    }
  s.texture = {size, size, 3, std::vector<std::uint8_t>(static_cast<size_t>(size) * size * 3)};
  const Eigen::Matrix2d to_material = uv_map.inverse();
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const Eigen::Vector2d uv((x + 0.5) / size, (y + 0.5) / size);
      const double c = coloured ? albedo(to_material * (uv - uv_offset)) : 0.5;
      for (int k = 0; k < 3; ++k)
        s.texture.pixels[(static_cast<size_t>(y) * size + x) * 3 + k] =
            static_cast<std::uint8_t>(std::lround(255 * c));
    }
  return s;
}

// The reference lies flat with a bump; the viewer's sheet is stretched and sheared along itself, moved, and
// its bump follows its material points.
Eigen::Vector3d reference_place(const Eigen::Vector2d& m) {
  return {m.x(), m.y(), 3 * std::exp(-m.squaredNorm() / 200)};
}
Eigen::Vector3d viewer_place(const Eigen::Vector2d& m) {
  Eigen::Matrix2d A;
  A << 1.08, 0.06, -0.04, 0.94;
  const Eigen::Vector2d p = A * m + Eigen::Vector2d(1.0, -0.5);
  return {p.x(), p.y(), 3 * std::exp(-m.squaredNorm() / 200) + 0.4};
}

TexturedScan textured(const SheetScan& s) {
  return {&s.positions, &s.triangles, &s.uvs, &s.corner_uvs, &s.texture};
}

struct Trial {
  MatchedVisemes matched;
  std::vector<Eigen::Vector3d> truth;  // V: the true place in the viewer's scan (rows present in viseme 1)
  double before_rms_mm = 0;
};

// Every reference vertex well inside the sheet gets an entry in the viewer's scan `shift_mm` along the skin
// from its true place, in a direction that turns slowly across the sheet (as a transfer's entries slide: with
// their neighbours, which is what the slide's stretch B is taken from).
Trial entries_off_by(const SheetScan& reference, const SheetScan& viewer, double shift_mm) {
  Trial t;
  const Eigen::Index V = reference.positions.rows();
  t.matched.coordinates.resize(V);
  t.matched.positions.assign(2, reference.positions.cast<double>());
  t.matched.present.assign(2, std::vector<std::uint8_t>(V, 0));
  t.truth.resize(V);
  const TriangleBvh bvh(viewer.positions, viewer.triangles);
  double sq = 0;
  long n = 0;
  for (Eigen::Index v = 0; v < V; ++v) {
    const Eigen::Vector2d m = reference.material[v];
    t.matched.present[0][v] = 1;
    if (m.cwiseAbs().maxCoeff() > 8) continue;
    const double angle = 0.1 * m.x() - 0.07 * m.y() + 1.0;
    const Eigen::Vector2d off = shift_mm * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    t.truth[v] = viewer_place(m);
    const Eigen::Vector3d start = bvh.closest(viewer_place(m + off).cast<float>()).point.cast<double>();
    t.matched.positions[1].row(v) = start.transpose();
    t.matched.present[1][v] = 1;
    sq += (start - t.truth[v]).squaredNorm();
    ++n;
  }
  t.before_rms_mm = std::sqrt(sq / static_cast<double>(n));
  return t;
}

struct Outcome {
  double rms_mm = 0;  // entries against their true places
  double slid_share = 0;
  long entries = 0;
};

Outcome measure(const Trial& t, const TextureSlideResult& r) {
  Outcome o;
  double sq = 0;
  long slid = 0;
  for (size_t v = 0; v < t.truth.size(); ++v) {
    if (!t.matched.present[1][v]) continue;
    sq += (t.matched.positions[1].row(v).transpose() - t.truth[v]).squaredNorm();
    slid += r.outcome[1][v] == TextureSlideOutcome::Slid;
    ++o.entries;
  }
  o.rms_mm = std::sqrt(sq / static_cast<double>(o.entries));
  o.slid_share = static_cast<double>(slid) / static_cast<double>(o.entries);
  return o;
}

const SheetScan& reference_scan() {
  static const SheetScan s = sheet_scan(0.7, 0.0, Eigen::Matrix2d::Identity() / 32.0,
                                        Eigen::Vector2d(0.5, 0.5), 256, reference_place);
  return s;
}

// The viewer's atlas turned by 90° and scaled against the reference's, its grid coarser and offset.
const SheetScan& viewer_scan() {
  static const SheetScan s = [] {
    Eigen::Matrix2d uv_map;
    uv_map << 0, -1 / 36.0, 1 / 36.0, 0;
    return sheet_scan(0.8, 0.3, uv_map, Eigen::Vector2d(0.45, 0.52), 256, viewer_place);
  }();
  return s;
}

}  // namespace

TEST_CASE(
    "texture slide: entries off along the skin come back to their true places, whatever each scan's atlas") {
  const std::vector<TexturedScan> scans{textured(reference_scan()), textured(viewer_scan())};
  const TextureSlider slider(scans, 0, {}, 2);
  REQUIRE(slider.usable());
  for (double shift : {0.4, 0.8, 1.2}) {
    Trial t = entries_off_by(reference_scan(), viewer_scan(), shift);
    const TextureSlideResult r = slider.slide(&t.matched, nullptr, 2);
    const Outcome o = measure(t, r);
    std::printf(
        "texture slide, entries %.1f mm off along the skin (%ld): %.3f mm RMS after, %.0f %% slid, "
        "correlation %.3f -> %.3f, slid %.3f mm RMS\n",
        shift, o.entries, o.rms_mm, 100 * o.slid_share, r.median_correlation_before[1],
        r.median_correlation_after[1], r.slide_rms_mm[1]);
    CHECK(t.before_rms_mm == doctest::Approx(shift).epsilon(0.05));
    CHECK(o.slid_share > 0.95);
    CHECK(o.rms_mm < 0.1 * shift + 0.03);
    CHECK(r.median_correlation_after[1] > 0.95);
    CHECK(r.median_correlation_after[1] > r.median_correlation_before[1]);
    CHECK(r.kept[0] == 0);  // the reference's own entries are its vertices
  }
  // Entries already at their places stay there.
  Trial t = entries_off_by(reference_scan(), viewer_scan(), 0.0);
  const TextureSlideResult r = slider.slide(&t.matched, nullptr, 2);
  CHECK(measure(t, r).rms_mm < 0.03);
}

TEST_CASE("texture slide: the viewer's scan noisy along its normal, the entries still come back") {
  SheetScan noisy = viewer_scan();
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.1f);
  for (Eigen::Index v = 0; v < noisy.positions.rows(); ++v) noisy.positions(v, 2) += noise(rng);
  const std::vector<TexturedScan> scans{textured(reference_scan()), textured(noisy)};
  Trial t = entries_off_by(reference_scan(), noisy, 0.8);
  const TextureSlideResult r = TextureSlider(scans, 0, {}, 2).slide(&t.matched, nullptr, 2);
  const Outcome o = measure(t, r);
  std::printf("texture slide, viewer noisy by 0.1 mm: %.3f mm RMS after (%.3f before), %.0f %% slid\n",
              o.rms_mm, t.before_rms_mm, 100 * o.slid_share);
  CHECK(o.slid_share > 0.9);
  CHECK(o.rms_mm < 0.2);
}

TEST_CASE("texture slide: nothing to match leaves every entry where it was") {
  Trial t = entries_off_by(reference_scan(), viewer_scan(), 0.8);
  const MatchedVisemes before = t.matched;
  auto unchanged = [&](const MatchedVisemes& m) { return m.positions[1] == before.positions[1]; };
  SUBCASE("a skin without colour") {
    const SheetScan plain = sheet_scan(0.7, 0.0, Eigen::Matrix2d::Identity() / 32.0,
                                       Eigen::Vector2d(0.5, 0.5), 64, reference_place, false);
    const TextureSlideResult r =
        TextureSlider({textured(plain), textured(viewer_scan())}, 0, {}, 2).slide(&t.matched);
    CHECK(unchanged(t.matched));
    CHECK(r.kept[1] == 0);
    long no_patch = 0;
    for (auto o : r.outcome[1]) no_patch += o == TextureSlideOutcome::NoReferencePatch;
    CHECK(no_patch > 0);
  }
  SUBCASE("a viewer without texture") {
    SheetScan bare = viewer_scan();
    bare.texture = {};
    const TextureSlideResult r =
        TextureSlider({textured(reference_scan()), textured(bare)}, 0, {}, 2).slide(&t.matched);
    CHECK(unchanged(t.matched));
    CHECK(r.tried[1] == 0);
  }
  SUBCASE("the slide turned off") {
    TextureSlideOptions off;
    off.enabled = false;
    const TextureSlider slider({textured(reference_scan()), textured(viewer_scan())}, 0, off, 2);
    CHECK_FALSE(slider.usable());
    slider.slide(&t.matched);
    CHECK(unchanged(t.matched));
  }
  SUBCASE("matched visemes of other scans are refused") {
    const TextureSlider slider({textured(reference_scan()), textured(viewer_scan())}, 0, {}, 2);
    MatchedVisemes wrong = t.matched;
    wrong.coordinates.resize(10);
    CHECK_THROWS_AS(slider.slide(&wrong), Error);
  }
}

TEST_CASE("texture slide: the result does not depend on the thread count") {
  const std::vector<TexturedScan> scans{textured(reference_scan()), textured(viewer_scan())};
  Trial one = entries_off_by(reference_scan(), viewer_scan(), 0.8), two = one;
  TextureSlider(scans, 0, {}, 1).slide(&one.matched, nullptr, 1);
  TextureSlider(scans, 0, {}, 2).slide(&two.matched, nullptr, 2);
  CHECK(one.matched.positions[1] == two.matched.positions[1]);
}

TEST_CASE("texture slide: entries that correlate nowhere are left out, but the inner lip's") {
  // The viewer's skin past material x = 0 painted with colours that have nothing to do with the reference's.
  SheetScan scrambled = viewer_scan();
  Eigen::Matrix2d uv_map;
  uv_map << 0, -1 / 36.0, 1 / 36.0, 0;
  const Eigen::Matrix2d to_material = uv_map.inverse();
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> grey(0, 255);
  const int size = scrambled.texture.width;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const Eigen::Vector2d uv((x + 0.5) / size, (y + 0.5) / size);
      if ((to_material * (uv - Eigen::Vector2d(0.45, 0.52))).x() <= 0) continue;
      const auto c = static_cast<std::uint8_t>(grey(rng));
      for (int k = 0; k < 3; ++k) scrambled.texture.pixels[(static_cast<size_t>(y) * size + x) * 3 + k] = c;
    }
  const std::vector<TexturedScan> scans{textured(reference_scan()), textured(scrambled)};
  // A band of the sheet (material y > 4) stands for the inner lip.
  auto trial = [&](const TextureSlideOptions& options, TextureSlideResult* r) {
    Trial t = entries_off_by(reference_scan(), scrambled, 0.4);
    t.matched.inner_lip.assign(t.truth.size(), 0);
    for (size_t v = 0; v < t.truth.size(); ++v) t.matched.inner_lip[v] = reference_scan().material[v].y() > 4;
    *r = TextureSlider(scans, 0, options, 2).slide(&t.matched, nullptr, 2);
    const std::vector<std::uint8_t> present = t.matched.present[1];
    drop_uncorrelated(options, r, &t.matched);
    return std::make_pair(present, t.matched.present[1]);
  };
  TextureSlideResult r;
  const auto [before, after] = trial({}, &r);
  long scrambled_skin = 0, scrambled_left_out = 0, lip_left_out = 0, clean_left_out = 0, left_out = 0;
  for (size_t v = 0; v < before.size(); ++v) {
    if (!before[v]) continue;
    const Eigen::Vector2d m = reference_scan().material[v];
    const bool gone = !after[v];
    left_out += gone;
    if (m.y() > 4) {
      lip_left_out += gone;
    } else if (m.x() > 3) {  // the patches (±3.2 mm at the coarsest level) lie wholly on the scrambled skin
      ++scrambled_skin;
      scrambled_left_out += gone;
    } else if (m.x() < -3) {
      clean_left_out += gone;
    }
  }
  std::printf("texture slide, skin with unrelated colours: %ld of %ld entries there left out, %ld in all\n",
              scrambled_left_out, scrambled_skin, left_out);
  REQUIRE(scrambled_skin > 50);
  CHECK(scrambled_left_out >= 0.9 * static_cast<double>(scrambled_skin));
  CHECK(lip_left_out == 0);
  CHECK(clean_left_out == 0);
  CHECK(r.left_out[1] == left_out);
  CHECK(r.left_out[0] == 0);
  // Turned off, every entry stays.
  TextureSlideOptions keep;
  keep.drop_uncorrelated = false;
  const auto [kept_before, kept_after] = trial(keep, &r);
  CHECK(kept_after == kept_before);
  CHECK(r.left_out[1] == 0);
}
