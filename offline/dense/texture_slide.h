// The slide of matched points along their scans to where each scan's colour around the point looks as the
// reference scan's does around its vertex (issue 13): Lucas–Kanade on the skin's texture.
//
// The markers place a matched point along the skin only as finely as they are spaced, and the normals only
// where the skin curves (normal_slide.h). The skin's own colour (pores, the lips' grain, freckles, the
// painted dots) moves with it, so a textured scan says where along itself each physical point went. For a
// reference vertex p with tangent basis E (3 × 2) and a viseme's matched point m with tangent basis F (E
// turned as the reference's normal turns into the scan's there), the slide t (2-vector, mm, along F)
// minimises
//
//   Σ_g ( Î_d(m + F (t + B g)) − Î_r(p + E g) )²  +  λ |t|² / σ_t²
//
// over a square grid of tangent offsets g (mm), Î the colours of the patch normalised to zero mean and unit
// variance (so a scan lit or exposed differently still matches), B (2 × 2) the skin's local stretch, from
// the matched points of the vertex's neighbours, and σ_t how far a point may move for it. Each scan's colour
// at a point of its tangent plane comes from its own texture through its own UV map, affine over the patch
// and fitted to the scan's vertices there; the matched point is then where the scan's UV map carries the
// texture point found (uv_locator.h). No UV coordinate is compared between scans: each scan's atlas,
// triangulation and image are its own. Gauss–Newton, coarse to fine over the texture blurred by a few
// widths, from the best of a few starts. A slide is kept only where the patches then correlate well (ZNCC)
// and better than before; every other point stays.
//
// Measured (issue 13; moving region, correspondence RMS at the same physical points, sample / unseen-lips
// variant / face × 1.2 / × 0.8, the scans' textures 512²): without the slide 0.842 / 0.914 / 1.053 / 0.695
// mm; two levels (0.6, 0.25 mm) with each UV map a single triangle's 0.832 mm on the sample (the scans'
// noise tilts a triangle's map by a fifth); fitted over the patch's vertices, but the patch's texture
// point and the match taken from the fit 0.823 mm (the entries 0.842 → 0.823 mm from their true places);
// the reference vertex's own texture point and the match located through the UV map 0.689 / 0.750 / 0.915 /
// 0.523; a third, coarser level (1.2 mm, ±3.2 mm) and the slide run right after the transfer 0.650 / 0.685 /
// 0.813; the grid search at the start 0.643 / 0.670 / 0.797 / 0.485 mm. With the sample's 1024² textures
// (`densehead demo`) 0.582 mm.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "common/mesh.h"
#include "dense/normal_transfer.h"

namespace dh {

// One level of the coarse-to-fine search: the texture blurred by a Gaussian of `blur_mm` (on the skin), the
// patch's half-width on the reference's tangent plane (mm).
struct TextureLevel {
  double blur_mm = 0.25, window_mm = 1.6;
};

struct TextureSlideOptions {
  bool enabled = true;
  // Coarse to fine: the coarse level reaches a point a millimetre or two off, the fine one places it.
  std::vector<TextureLevel> levels = {{1.2, 3.2}, {0.6, 1.6}, {0.25, 1.6}};
  int samples = 9;     // grid points per side (odd)
  int iterations = 6;  // Gauss–Newton steps per level
  // The coarsest level's start: the best of a (2·search_steps + 1)² grid of slides within ±search_mm.
  double search_mm = 1.2;
  int search_steps = 1;
  double max_slide_mm = 2.5;
  double prior_mm = 2.0;         // σ_t
  double prior_weight = 0.05;    // λ per grid point
  double min_correlation = 0.7;  // ZNCC the patches must reach (fine level) for the slide to be kept
  int stretch_rings = 2;         // B from the matched points of the neighbours within this many rings
  // The build's second pass slides the skin past the solved region only where the first model moves it at
  // least this far (mm) in some viseme (0 = all of it). Measured on the sample (moving region,
  // correspondence RMS; the second pass's time): all 0.645 mm, 2.1 s; 0.5 mm 0.645, 1.3 s; 1 mm 0.647, 1.0 s
  // (but face × 1.2 0.796 → 0.824 mm, and the whole sequence 0.454 → 0.507 mm: the skin that hardly moves
  // is most of the face, and the slide takes its scans' noise along it out); 2 mm 0.651, 0.6 s; none 0.669
  // mm, 0.5 s. Fidelity first: all of it.
  double second_pass_min_motion_mm = 0.0;
  // A patch whose colours vary less than this (0..1, RMS) has nothing to match. The sample's skin varies by
  // a grey level or two over a patch (8-bit): at 0.004 most of it stayed (the moving region's entries 0.842
  // → 0.823 mm from their true places), at 0.002 0.800, at 0.001 and 0.0005 0.782 mm.
  double min_contrast = 0.0005;
  // An entry whose patch correlates with the reference's neither where it lies nor wherever it slides is
  // left out of the densification (drop_uncorrelated), but on the inner lip, whose faint grain seldom
  // correlates and whose vertices have no other skin to be solved from. Measured (issue 13; moving region,
  // sample / unseen-lips / face × 1.2; the whole sequence's lip error): kept 0.643 / 0.670 / 0.797 mm,
  // 1.884 mm; left out from the second pass only 0.643 / 0.668 / 0.775, 1.884; from both passes 0.643 /
  // 0.663 / 0.716, 1.846 mm (those entries were 2.1–2.3 mm from their true places at × 1.2); the inner lip's
  // too 0.643 / 0.661 / 0.713, but 1.967 mm. A second, wider search for the uncorrelated ones (±3–8 mm,
  // kept where it then correlated) found mostly false matches past 4 mm: alone it raised the lip error to
  // 2.0–2.5 mm; before leaving the rest out it gave × 1.2 0.713 mm rather than 0.716, for no gain elsewhere.
  bool drop_uncorrelated = true;
};

// A scan as the slide sees it: positions in the head frame (mm), its triangles, UVs (per vertex, or per
// corner when `corner_uvs` has 3F rows) and colour map. A scan without texture or UVs is left alone.
struct TexturedScan {
  const RowMatrixX3f* positions = nullptr;
  const RowMatrixX3i* triangles = nullptr;
  const RowMatrixX2f* uvs = nullptr;
  const RowMatrixX2f* corner_uvs = nullptr;
  const Image* texture = nullptr;
};

// What became of one entry.
enum class TextureSlideOutcome : std::uint8_t {
  NotLooked,         // not an entry, the reference's, on the rim or skipped
  NoReferencePatch,  // the reference's skin around the vertex: too little of it, a UV seam, no contrast
  NoFrame,           // the viseme's UV map around the entry: too few vertices or a seam
  Uncorrelated,      // the patches never correlated as well as min_correlation
  NotBetter,         // the slide did not correlate better than the entry as it was
  OffTexture,        // the slide led to a texture point no triangle holds
  Slid,
};

struct TextureSlideResult {
  std::vector<std::vector<TextureSlideOutcome>> outcome;  // d × V
  std::vector<std::vector<float>> correlation;  // d × V: ZNCC where the entry ends (NaN: not looked at)
  std::vector<long> tried, kept;                // d: entries looked at, and slid
  std::vector<long> left_out;                   // d: entries drop_uncorrelated took out (0 until then)
  std::vector<double> slide_rms_mm;             // d: RMS slide of the kept ones
  std::vector<double> median_correlation_before, median_correlation_after;  // d: ZNCC of the kept ones
};

// The scans prepared once (their textures blurred for each level, closest points, UV maps), for one slide
// or several (the transfer's entries, then the second pass's).
class TextureSlider {
 public:
  // `scans` in viseme order, `reference` their reference; the meshes and textures they point to must
  // outlive the slider. A reference without
  // texture or UVs, or options.enabled false, makes a slider that slides nothing.
  TextureSlider(const std::vector<TexturedScan>& scans, int reference,
                const TextureSlideOptions& options = {}, int threads = 2);
  ~TextureSlider();
  TextureSlider(const TextureSlider&) = delete;
  TextureSlider& operator=(const TextureSlider&) = delete;

  bool usable() const;
  // Slides the present entries of `matched` (d visemes over the reference's V vertices, as the scans) in
  // every textured viseme but the reference, rim vertices and `skip` (V, optional) aside, and says what it
  // did. Vertices are processed over `threads` workers (0 = all cores; results do not depend on it). Throws
  // dh::Error when `matched` does not match the scans.
  TextureSlideResult slide(MatchedVisemes* matched, const std::vector<std::uint8_t>* skip = nullptr,
                           int threads = 2) const;

 private:
  struct Views;
  TextureSlideOptions options_;
  std::unique_ptr<Views> views_;
};

// Takes out of `matched` the entries that `slid` found uncorrelated both where they lay and wherever they
// slid (TextureSlideOptions::drop_uncorrelated), the inner lip's aside, and counts them in slid->left_out.
// A vertex left with no entry is solved from its neighbours and the prior (densify.h).
void drop_uncorrelated(const TextureSlideOptions& options, TextureSlideResult* slid, MatchedVisemes* matched);

}  // namespace dh
