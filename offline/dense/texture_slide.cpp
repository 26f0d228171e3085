// The slide of matched points to where their scans' texture matches the reference's (see texture_slide.h).
#include "dense/texture_slide.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <memory>

#include "common/error.h"
#include "common/mesh_adjacency.h"
#include "common/mesh_normals.h"
#include "common/parallel_for.h"
#include "dense/closest_point.h"
#include "dense/patch_sampling.h"
#include "dense/uv_locator.h"

namespace dh {
namespace {

// A reference sample whose texture point lies on no triangle, or on one farther than this (mm) from the grid
// point, is off the skin (over an opening, past the border, on another island of the atlas): it is left out
// of the patch. The grid's corners lie off a skin of radius R by r²/2R, 0.6 mm for r = 4.5, R = 17 mm, and
// the linear UV map strays further on the coarse level's wide grid.
constexpr double kOffSkinMm = 1.0;
// A patch with less than this share of its grid on the skin has nothing to match.
constexpr double kMinPatchShare = 0.35;
// A UV map that misses the vertices by more than this (mm RMS) spans a seam.
constexpr double kSeamMm = 2.0;
// An edge whose UVs are this many times longer than the typical texels per mm say crosses a seam.
constexpr double kSeamStretch = 5.0;
// The fewest and the most vertices a UV map is fitted to.
constexpr size_t kMinUvVertices = 6, kMaxUvVertices = 128;
// A start whose coarsest patches correlate this well needs no search around it.
constexpr double kNearEnough = 0.9;
// Gauss–Newton stops when a step moves the point less than this (mm).
constexpr double kStillMm = 0.005;

void grey(const Image& image, GreyImage* out) {
  GreyImage& g = *out;
  g.width = image.width;
  g.height = image.height;
  g.px.resize(static_cast<size_t>(g.width) * g.height);
  const int c = image.channels;
  for (size_t i = 0; i < g.px.size(); ++i) {
    const std::uint8_t* p = &image.pixels[i * c];
    g.px[i] = c >= 3 ? static_cast<float>((0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]) / 255.0)
                     : static_cast<float>(p[0] / 255.0);
  }
}

// `line` (`length` texels) into `padded` with its end texels repeated `r` + 1 times each way, so that the
// filters below read texels −r − 1 … length + r without clamping each one; returns where texel 0 lies.
const float* pad_line(const float* line, int length, int r, std::vector<float>* padded) {
  padded->resize(static_cast<size_t>(length) + 2 * (r + 1));
  std::fill_n(padded->begin(), r + 1, line[0]);
  std::copy_n(line, length, padded->begin() + r + 1);
  std::fill_n(padded->begin() + r + 1 + length, r + 1, line[length - 1]);
  return padded->data() + r + 1;
}

// One box filter of `width` texels (odd) along each row, by a running sum, the borders clamped: its cost
// does not grow with the width.
void box_rows(const Texels& in, Texels* out, int rows, int length, int width) {
  const int r = width / 2;
  std::vector<float> padded;
  for (int row = 0; row < rows; ++row) {
    const float* at = pad_line(&in[static_cast<size_t>(row) * length], length, r, &padded);
    float* to = &(*out)[static_cast<size_t>(row) * length];
    double sum = 0;
    for (int i = -r; i <= r; ++i) sum += at[i];
    for (int i = 0; i < length; ++i) {
      to[i] = static_cast<float>(sum / width);
      sum += at[i + r + 1] - at[i - r];
    }
  }
}

// The same box filter down each column, every column's running sum carried at once so that the image is
// read row by row (walking one column at a time misses the cache on every texel of a 1024² image).
void box_columns(const Texels& in, Texels* out, int rows, int length, int width) {
  const int r = width / 2;
  auto row_at = [&](int i) { return &in[static_cast<size_t>(std::clamp(i, 0, rows - 1)) * length]; };
  std::vector<double> sum(length, 0.0);
  for (int i = -r; i <= r; ++i) {
    const float* line = row_at(i);
    for (int x = 0; x < length; ++x) sum[x] += line[x];
  }
  for (int y = 0; y < rows; ++y) {
    float* to = &(*out)[static_cast<size_t>(y) * length];
    const float *enter = row_at(y + r + 1), *leave = row_at(y - r);
    for (int x = 0; x < length; ++x) {
      to[x] = static_cast<float>(sum[x] / width);
      sum[x] += enter[x] - leave[x];
    }
  }
}

// Scratch images that one worker reuses from level to level and scan to scan: each fresh 4 MB costs its page
// faults (huge_page_allocator.h).
struct BlurScratch {
  GreyImage grey, blurred;
  Texels pass;
};

// `in` blurred by (nearly) a Gaussian of σ texels into `out`, `pass` holding the first pass: below 1.2
// texels the sampled Gaussian, above it three box filters each way whose widths give that variance (within a
// few per cent of a Gaussian's shape). The coarse levels' σ is several texels at 1024², where a sampled
// kernel costs that many times more per texel.
void blur(const GreyImage& in, double sigma, GreyImage* out, Texels* pass) {
  out->width = in.width;
  out->height = in.height;
  out->px.resize(in.px.size());
  pass->resize(in.px.size());
  if (sigma < 0.3) {
    std::copy(in.px.begin(), in.px.end(), out->px.begin());
    return;
  }
  if (sigma < 1.2) {  // about a texel: the sampled Gaussian itself, separable
    const int radius = static_cast<int>(std::ceil(3 * sigma));
    std::vector<double> kernel(2 * radius + 1);
    double sum = 0;
    for (int k = -radius; k <= radius; ++k)
      sum += kernel[k + radius] = std::exp(-0.5 * k * k / (sigma * sigma));
    for (double& k : kernel) k /= sum;
    // Each texel's sum in the kernel's order, accumulated a row at a time (so that it vectorises).
    const int w = in.width, h = in.height;
    std::vector<float> padded;
    std::vector<double> acc(w);
    for (int y = 0; y < h; ++y) {
      const float* at = pad_line(&in.px[static_cast<size_t>(y) * w], w, radius, &padded);
      std::fill(acc.begin(), acc.end(), 0.0);
      for (int k = -radius; k <= radius; ++k)
        for (int x = 0; x < w; ++x) acc[x] += kernel[k + radius] * at[x + k];
      std::copy(acc.begin(), acc.end(), &(*pass)[static_cast<size_t>(y) * w]);
    }
    for (int y = 0; y < h; ++y) {
      std::fill(acc.begin(), acc.end(), 0.0);
      for (int k = -radius; k <= radius; ++k) {
        const float* row = &(*pass)[static_cast<size_t>(std::clamp(y + k, 0, h - 1)) * w];
        for (int x = 0; x < w; ++x) acc[x] += kernel[k + radius] * row[x];
      }
      std::copy(acc.begin(), acc.end(), &out->px[static_cast<size_t>(y) * w]);
    }
    return;
  }
  // A box of odd width w has variance (w² − 1)/12: three of them make σ² when w² = 4σ² + 1.
  const int width =
      std::max(1, 2 * static_cast<int>(std::lround((std::sqrt(4 * sigma * sigma + 1) - 1) / 2)) + 1);
  for (int round = 0; round < 3; ++round) {
    box_rows(round == 0 ? in.px : out->px, pass, in.height, in.width, width);
    box_columns(*pass, &out->px, in.height, in.width, width);
  }
}

// One scan ready for the slide: closest points, smooth normals, its UV map and its inverse (uv_locator.h),
// the mesh's one rings (for the local UV maps) and the texture blurred for each level.
struct ScanView {
  TexturedScan scan;  // a copy of the pointers: the meshes must outlive the slider, the list need not
  bool usable = false;
  std::unique_ptr<TriangleBvh> bvh;
  RowMatrixX3f smooth_normals;  // vertex normals averaged over 3 rings (as the transfer's)
  std::unique_ptr<UvLocator> locator;
  double texels_per_mm = 0;  // the median over the triangles
  std::vector<SampledImage> levels;
  // The one rings, all in one array: vertex v's at ring[ring_start[v]] … ring[ring_start[v + 1]] (the UV-map
  // fits walk them a few hundred thousand times).
  std::vector<int> ring_start, ring;
  std::vector<Eigen::Vector2d> vertex_uv;    // V, texels (a vertex's first corner's)

  Eigen::Vector2d uv_at(const ClosestPointHit& h) const {
    const auto& c = locator->uv(h.triangle);
    return h.barycentric[0] * c[0] + h.barycentric[1] * c[1] + h.barycentric[2] * c[2];
  }
  Eigen::Vector3d normal_at(const ClosestPointHit& h) const {
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c)
      n += h.barycentric[c] * smooth_normals.row((*scan.triangles)(h.triangle, c)).cast<double>().transpose();
    return n.squaredNorm() > 0 ? n.normalized() : n;
  }
};

bool has_texture(const TexturedScan& s) {
  if (!s.positions || !s.triangles || !s.texture || s.texture->empty() || s.texture->channels < 1)
    return false;
  const Eigen::Index F = s.triangles->rows();
  return (s.corner_uvs && s.corner_uvs->rows() == 3 * F) || (s.uvs && s.uvs->rows() == s.positions->rows());
}

// The view of one scan; each level's blur converted to texels by the scan's median texel size on the skin.
ScanView view_of(const TexturedScan& s, const TextureSlideOptions& opt, BlurScratch* scratch) {
  ScanView v;
  v.scan = s;
  if (!has_texture(s)) return v;
  const auto& T = *s.triangles;
  const auto& X = *s.positions;
  const Eigen::Index F = T.rows();
  static const RowMatrixX2f kNone;
  v.locator = std::make_unique<UvLocator>(X, T, s.uvs ? *s.uvs : kNone, s.corner_uvs ? *s.corner_uvs : kNone,
                                          s.texture->width, s.texture->height);
  std::vector<double> mm_per_texel;
  for (Eigen::Index f = 0; f < F; ++f) {
    const auto& c = v.locator->uv(static_cast<int>(f));
    const double uv_area =
        std::abs((c[1] - c[0]).x() * (c[2] - c[0]).y() - (c[1] - c[0]).y() * (c[2] - c[0]).x()) / 2;
    const double area = (v.locator->corner(f, 1) - v.locator->corner(f, 0))
                            .cross(v.locator->corner(f, 2) - v.locator->corner(f, 0))
                            .norm() /
                        2;
    if (uv_area > 1e-9 && area > 0) mm_per_texel.push_back(std::sqrt(area / uv_area));
  }
  if (mm_per_texel.empty()) return v;
  std::nth_element(mm_per_texel.begin(), mm_per_texel.begin() + mm_per_texel.size() / 2, mm_per_texel.end());
  const double texel_mm = mm_per_texel[mm_per_texel.size() / 2];
  v.texels_per_mm = 1 / texel_mm;
  grey(*s.texture, &scratch->grey);
  for (const TextureLevel& l : opt.levels) {
    blur(scratch->grey, l.blur_mm / texel_mm, &scratch->blurred, &scratch->pass);
    v.levels.emplace_back(scratch->blurred);
  }
  v.vertex_uv.assign(X.rows(), Eigen::Vector2d::Zero());
  for (Eigen::Index f = F - 1; f >= 0; --f)
    for (int c = 0; c < 3; ++c) v.vertex_uv[T(f, c)] = v.locator->uv(static_cast<int>(f))[c];
  const std::vector<std::vector<int>> one_rings = vertex_neighbours(T, X.rows());
  v.ring_start.assign(one_rings.size() + 1, 0);
  for (size_t a = 0; a < one_rings.size(); ++a)
    v.ring_start[a + 1] = v.ring_start[a] + static_cast<int>(one_rings[a].size());
  v.ring.reserve(v.ring_start.back());
  for (const std::vector<int>& r : one_rings) v.ring.insert(v.ring.end(), r.begin(), r.end());
  v.bvh = std::make_unique<TriangleBvh>(X, T);
  v.smooth_normals = smoothed_vertex_normals(T, vertex_normals(X, T), 3);
  v.usable = true;
  return v;
}

// The scan's UV map around `centre`, affine in the tangent offsets along `basis`: uv ≈ origin + map · y, y =
// basisᵀ (x − centre), fitted by least squares to the vertices within `radius` of it reached from `seeds`
// through the mesh. One triangle's own map would do on clean geometry, but the scans' noise moves each vertex
// with its texture by a few tenths of a millimetre, which tilts a triangle's map by a fifth; over the
// patch's few dozen vertices it averages out. False where too few vertices or a seam (UVs that the affine
// map misses by more than a texel RMS).
struct UvMap {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  Eigen::Matrix2d map = Eigen::Matrix2d::Zero();  // texels per mm
};

// The buffers of local_uv_map, one set per worker thread and kept between calls: it runs once per entry
// and once per reference vertex, and its lists would otherwise be allocated anew each time.
struct UvMapScratch {
  std::vector<std::uint32_t> stamps;  // per scan vertex: == stamp where `found` holds it
  std::uint32_t stamp = 0;
  std::vector<int> found;
  std::vector<Eigen::Vector3d> design;
  std::vector<std::uint8_t> use;
  std::vector<double> miss, sorted;
};

// The scan's vertices for the UV map around `centre` into w->found: ring by ring from `seeds` through the
// mesh, within `radius`, never across a seam, up to kMaxUvVertices (a dense scan's patch holds hundreds,
// which would cost more than they add); where the scan is coarse, the radius grows until there are enough.
void gather_patch_vertices(const ScanView& scan, std::initializer_list<int> seeds,
                           const Eigen::Vector3d& centre, double radius, UvMapScratch* w) {
  const auto& X = *scan.scan.positions;
  std::vector<int>& found = w->found;
  found.assign(seeds.begin(), seeds.end());
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end()), found.end());
  // Which vertices `found` holds, by a stamp per vertex rather than a search of the list (up to 128 of
  // them, for each of their neighbours).
  if (w->stamps.size() < static_cast<size_t>(X.rows())) w->stamps.assign(X.rows(), 0), w->stamp = 0;
  if (++w->stamp == 0) std::fill(w->stamps.begin(), w->stamps.end(), 0), w->stamp = 1;
  for (int v : found) w->stamps[v] = w->stamp;
  auto known = [&](int b) { return w->stamps[b] == w->stamp; };
  // Each ring is the stretch of `found` that the ring before it added.
  for (int grow = 0; grow < 4 && found.size() < kMinUvVertices; ++grow, radius *= 1.5) {
    size_t ring_begin = 0, ring_end = found.size();
    while (ring_begin < ring_end && found.size() < kMaxUvVertices) {
      for (size_t i = ring_begin; i < ring_end; ++i) {
        const int a = found[i];
        for (int k = scan.ring_start[a]; k < scan.ring_start[a + 1]; ++k) {
          const int b = scan.ring[k];
          if (found.size() >= kMaxUvVertices || known(b)) continue;
          if ((X.row(b).cast<double>().transpose() - centre).squaredNorm() > radius * radius) continue;
          // Not across a seam: an edge whose UVs span far more texture than its length says.
          const double edge_mm = (X.row(b) - X.row(a)).norm();
          if ((scan.vertex_uv[b] - scan.vertex_uv[a]).norm() >
              kSeamStretch * scan.texels_per_mm * edge_mm + 1)
            continue;
          found.push_back(b);
          w->stamps[b] = w->stamp;
        }
      }
      ring_begin = ring_end;
      ring_end = found.size();
    }
  }
}

bool local_uv_map(const ScanView& scan, std::initializer_list<int> seeds, const Eigen::Vector3d& centre,
                  const Eigen::Matrix<double, 3, 2>& basis, double radius, UvMap* out) {
  const auto& X = *scan.scan.positions;
  thread_local UvMapScratch scratch;
  UvMapScratch& w = scratch;
  gather_patch_vertices(scan, seeds, centre, radius, &w);
  const std::vector<int>& found = w.found;
  // Where the scan is so coarse that even the grown radius holds few vertices, its triangles are large
  // against its noise, and the few there are fit the map as they are.
  if (found.size() < 3) return false;
  const bool coarse = found.size() < kMinUvVertices;
  // Least squares, then again without the vertices it misses by more than 3× the median (another island
  // of the atlas reached through the mesh, a fold of the UVs at the mouth's corners).
  std::vector<Eigen::Vector3d>& design = w.design;
  design.resize(found.size());
  for (size_t i = 0; i < found.size(); ++i) {
    const Eigen::Vector2d y = basis.transpose() * (X.row(found[i]).cast<double>().transpose() - centre);
    design[i] = {1, y.x(), y.y()};
  }
  std::vector<std::uint8_t>& use = w.use;
  use.assign(found.size(), 1);
  Eigen::Matrix<double, 3, 2> P;
  std::vector<double>& miss = w.miss;
  miss.resize(found.size());
  size_t used = found.size();
  for (int round = 0; round < 2; ++round) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Matrix<double, 3, 2> B = Eigen::Matrix<double, 3, 2>::Zero();
    for (size_t i = 0; i < found.size(); ++i)
      if (use[i])
        A += design[i] * design[i].transpose(), B += design[i] * scan.vertex_uv[found[i]].transpose();
    P = A.ldlt().solve(B);  // rows: origin, d/dy1, d/dy2
    if (!P.allFinite()) return false;
    for (size_t i = 0; i < found.size(); ++i)
      miss[i] = (P.transpose() * design[i] - scan.vertex_uv[found[i]]).norm();
    if (round == 1 || coarse) break;
    std::vector<double>& sorted = w.sorted;
    sorted.assign(miss.begin(), miss.end());
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double limit = std::max(3 * sorted[sorted.size() / 2], 0.5);
    used = 0;
    for (size_t i = 0; i < found.size(); ++i) used += use[i] = miss[i] <= limit;
    if (used < kMinUvVertices || 2 * used < found.size()) return false;
  }
  out->origin = P.row(0).transpose();
  out->map.col(0) = P.row(1).transpose();
  out->map.col(1) = P.row(2).transpose();
  const double det = std::abs(out->map.determinant());
  double sq = 0;
  for (size_t i = 0; i < found.size(); ++i)
    if (use[i]) sq += miss[i] * miss[i];
  // The residual in mm: texels² over the map's area scale (texels² per mm²).
  return det > 1e-9 && sq / static_cast<double>(used) / det <= kSeamMm * kSeamMm;
}

// Two unit vectors spanning the plane normal to n.
Eigen::Matrix<double, 3, 2> tangent_basis(const Eigen::Vector3d& n) {
  const Eigen::Vector3d a = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  Eigen::Matrix<double, 3, 2> E;
  E.col(0) = n.cross(a).normalized();
  E.col(1) = n.cross(E.col(0));
  return E;
}

// The reference's patch around one vertex: the grid offsets on the skin and, per level, their colours
// normalised to zero mean and unit variance.
struct ReferencePatch {
  Eigen::Vector3d point, normal;
  Eigen::Matrix<double, 3, 2> basis;
  std::vector<std::vector<Eigen::Vector2d>> offsets;  // level × its grid points on the skin
  std::vector<std::vector<double>> colour;            // level × offsets
  bool valid = false;
};

// Normalises `c` to zero mean, unit variance in place; false where it hardly varies.
bool normalise(std::vector<double>* c, double min_contrast) {
  const double n = static_cast<double>(c->size());
  double mean = 0, sq = 0;
  for (double x : *c) mean += x;
  mean /= n;
  for (double x : *c) sq += (x - mean) * (x - mean);
  const double sd = std::sqrt(sq / n);
  if (sd < min_contrast) return false;
  for (double& x : *c) x = (x - mean) / sd;
  return true;
}

ReferencePatch reference_patch(const ScanView& ref, int vertex, const TextureSlideOptions& opt) {
  ReferencePatch p;
  p.point = ref.scan.positions->row(vertex).cast<double>().transpose();
  p.normal = ref.smooth_normals.row(vertex).cast<double>().transpose();
  if (p.normal.squaredNorm() == 0) return p;
  p.normal.normalize();
  p.basis = tangent_basis(p.normal);
  // The UV map fitted over the finest patch (wider ones span more folds of the atlas), extrapolated over
  // the coarser ones.
  UvMap uv;
  if (!local_uv_map(ref, {vertex}, p.point, p.basis, opt.levels.back().window_mm * std::sqrt(2.0) + 0.5, &uv))
    return p;
  uv.origin = ref.vertex_uv[vertex];  // the vertex's own texture point: exactly where its skin is
  const int n = std::max(1, opt.samples);
  std::vector<std::vector<double>> colour(ref.levels.size());
  p.offsets.resize(ref.levels.size());
  // The grid points on the skin and their texture points, for the last window: levels of the same window
  // (the middle and fine ones) share them, and locating is most of a reference patch's cost.
  double located_window = -1;
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> on_skin_points;  // (g, its texture point)
  for (size_t l = 0; l < ref.levels.size(); ++l) {
    const double w = opt.levels[l].window_mm, step = n > 1 ? 2 * w / (n - 1) : 0;
    if (w != located_window) {
      on_skin_points.clear();
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const Eigen::Vector2d g(-w + i * step, -w + j * step);
          // On the skin where some triangle holds the grid point's texture point near where the grid says.
          const Eigen::Vector2d u = uv.origin + uv.map * g;
          Eigen::Vector3d on_skin;
          double texel_area;
          int triangle;
          if (ref.locator->locate(u, &on_skin, &texel_area, &triangle) &&
              !((on_skin - p.point - p.basis * g).squaredNorm() > kOffSkinMm * kOffSkinMm))
            on_skin_points.emplace_back(g, u);
        }
      located_window = w;
    }
    for (const auto& [g, u] : on_skin_points) {
      double gx, gy;
      colour[l].push_back(ref.levels[l].sample(u.x(), u.y(), &gx, &gy));
      p.offsets[l].push_back(g);
    }
    // A coarser level that sees too little skin (over an opening) or no contrast is left out for this
    // vertex; the finest must be there.
    const bool usable = static_cast<double>(p.offsets[l].size()) >= kMinPatchShare * n * n &&
                        normalise(&colour[l], opt.min_contrast);
    if (!usable) {
      if (l + 1 == ref.levels.size()) return p;
      p.offsets[l].clear();
    }
  }
  p.colour = std::move(colour);
  p.valid = true;
  return p;
}

// The viseme's side of one entry: where the point lies on its scan, the scan's tangent basis there (the
// reference's turned with the normal), the skin's stretch B and the map of slides into UV.
struct TargetFrame {
  Eigen::Vector3d point;
  ClosestPointHit hit;
  Eigen::Matrix<double, 3, 2> basis;
  Eigen::Matrix2d stretch = Eigen::Matrix2d::Identity();
  Eigen::Matrix2d to_uv;  // texels per mm of slide along `basis`
  Eigen::Vector2d uv;
};

// The skin's stretch around the vertex from its neighbours' matched points: B with q_j ≈ B o_j, o_j the
// neighbours' reference offsets in E, q_j their matched points' offsets in F, ridged towards the identity.
Eigen::Matrix2d local_stretch(const ReferencePatch& p, const TargetFrame& t,
                              const std::vector<int>& neighbours, const RowMatrixX3f& ref_positions,
                              const Eigen::MatrixX3d& matched, const std::vector<std::uint8_t>& present) {
  Eigen::Matrix2d oo = Eigen::Matrix2d::Zero(), qo = Eigen::Matrix2d::Zero();
  int count = 0;
  for (int j : neighbours) {
    if (!present[j]) continue;
    const Eigen::Vector2d o =
        p.basis.transpose() * (ref_positions.row(j).cast<double>().transpose() - p.point);
    const Eigen::Vector2d q = t.basis.transpose() * (matched.row(j).transpose() - t.point);
    oo += o * o.transpose();
    qo += q * o.transpose();
    ++count;
  }
  const double ridge = 0.1 * oo.trace() / 2;
  if (count < 3 || !(ridge > 1e-12)) return Eigen::Matrix2d::Identity();
  const Eigen::Matrix2d B =
      (qo + ridge * Eigen::Matrix2d::Identity()) * (oo + ridge * Eigen::Matrix2d::Identity()).inverse();
  return B;
}

// The patches' normalised correlation at slide t on `level`, and (when JtJ, Jtr given) the Gauss–Newton
// terms of Σ (Î_d − Î_r)². Called a few million times per build, a few dozen per entry: its buffers live
// on the stack.
double correlate(const ReferencePatch& p, const TargetFrame& t, const ScanView& scan, size_t level,
                 const Eigen::Vector2d& slide, const TextureSlideOptions& opt, Eigen::Matrix2d* JtJ,
                 Eigen::Vector2d* Jtr) {
  const std::vector<Eigen::Vector2d>& offsets = p.offsets[level];
  const size_t n = offsets.size();
  // Each sample's value and its derivative by the slide (d value / d t, two components).
  constexpr size_t kStack = 128;
  std::array<double, 3 * kStack> stack;
  std::vector<double> heap;
  double* value = stack.data();
  if (n > kStack) heap.resize(3 * n), value = heap.data();
  double *d0 = value + n, *d1 = value + 2 * n;
  const PatchPlacement at{t.uv + t.to_uv * slide, t.to_uv * t.stretch, t.to_uv};
  sample_patch(scan.levels[level], at, offsets.data(), n, value, d0, d1);
  // The sums over the samples in four lanes (sample k in lane k mod 4), added up in one order: the
  // compiler keeps the lanes in vector registers, and every machine gets the same numbers.
  const size_t n4 = n & ~size_t{3};
  auto lanes = [](const std::array<double, 4>& l) { return (l[0] + l[1]) + (l[2] + l[3]); };
  std::array<double, 4> sum_v{}, sum_d0{}, sum_d1{};
  for (size_t k = 0; k < n4; k += 4)
    for (size_t j = 0; j < 4; ++j) sum_v[j] += value[k + j], sum_d0[j] += d0[k + j], sum_d1[j] += d1[k + j];
  double mean = lanes(sum_v), dmean0 = lanes(sum_d0), dmean1 = lanes(sum_d1);
  for (size_t k = n4; k < n; ++k) mean += value[k], dmean0 += d0[k], dmean1 += d1[k];
  const double count = static_cast<double>(n);
  mean /= count;
  dmean0 /= count;
  dmean1 /= count;
  std::array<double, 4> sum_sq{};
  for (size_t k = 0; k < n4; k += 4)
    for (size_t j = 0; j < 4; ++j) sum_sq[j] += (value[k + j] - mean) * (value[k + j] - mean);
  double sq = lanes(sum_sq);
  for (size_t k = n4; k < n; ++k) sq += (value[k] - mean) * (value[k] - mean);
  const double sd = std::sqrt(sq / count);
  if (sd < 0.25 * opt.min_contrast) return -1;
  // Î_d = (value − mean) / sd; J = (d − d̄) / sd its derivative; the terms corr = Σ Î_d Î_r, JᵀJ, Jᵀ(Î_d −
  // Î_r).
  const double inverse_sd = 1 / sd;
  const double* reference = p.colour[level].data();
  enum { kCorr, kH00, kH01, kH11, kG0, kG1, kTerms };
  auto add_terms = [&](size_t k, double* to) {
    const double v = (value[k] - mean) * inverse_sd, r = v - reference[k];
    const double J0 = (d0[k] - dmean0) * inverse_sd, J1 = (d1[k] - dmean1) * inverse_sd;
    to[kCorr] += v * reference[k];
    to[kH00] += J0 * J0;
    to[kH01] += J0 * J1;
    to[kH11] += J1 * J1;
    to[kG0] += J0 * r;
    to[kG1] += J1 * r;
  };
  std::array<std::array<double, kTerms>, 4> lane_terms{};
  for (size_t k = 0; k < n4; k += 4)
    for (size_t j = 0; j < 4; ++j) add_terms(k + j, lane_terms[j].data());
  std::array<double, kTerms> terms;
  for (int i = 0; i < kTerms; ++i)
    terms[i] = (lane_terms[0][i] + lane_terms[1][i]) + (lane_terms[2][i] + lane_terms[3][i]);
  for (size_t k = n4; k < n; ++k) add_terms(k, terms.data());
  if (JtJ) {
    *JtJ << terms[kH00], terms[kH01], terms[kH01], terms[kH11];
    *Jtr << terms[kG0], terms[kG1];
  }
  return terms[kCorr] / count;
}

struct Slide {
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  double before = -1, after = -1;
};

// Gauss–Newton on the slide, coarse to fine (texture_slide.h).
Slide solve_slide(const ReferencePatch& p, const TargetFrame& t, const ScanView& scan,
                  const TextureSlideOptions& opt) {
  Slide s;
  const size_t fine = scan.levels.size() - 1;
  s.before = correlate(p, t, scan, fine, s.t, opt, nullptr, nullptr);
  bool searched = false, continue_search = true;
  for (size_t level = 0; level < scan.levels.size(); ++level) {
    if (p.offsets[level].empty()) continue;
    if (!searched && opt.search_steps > 0) {
      // The coarsest level first looks over a grid of slides for the best start: Gauss–Newton alone
      // follows the nearest slope, which on skin with fine grain need not lead to the match. Where the
      // patches already correlate well there, the start is near enough.
      searched = true;
      double best = correlate(p, t, scan, level, s.t, opt, nullptr, nullptr);
      if (best >= kNearEnough) continue_search = false;
      const double h = opt.search_mm / opt.search_steps;
      Eigen::Vector2d start = s.t;
      for (int i = -opt.search_steps; i <= opt.search_steps && continue_search; ++i)
        for (int j = -opt.search_steps; j <= opt.search_steps; ++j) {
          if (i == 0 && j == 0) continue;
          const Eigen::Vector2d c(i * h, j * h);
          const double corr = correlate(p, t, scan, level, c, opt, nullptr, nullptr);
          if (corr > best) best = corr, start = c;
        }
      s.t = start;
    }
    const double lambda =
        opt.prior_weight * static_cast<double>(p.offsets[level].size()) / (opt.prior_mm * opt.prior_mm);
    double last = -2;
    Eigen::Vector2d last_t = s.t;
    for (int it = 0; it < opt.iterations; ++it) {
      Eigen::Matrix2d JtJ;
      Eigen::Vector2d Jtr;
      const double corr = correlate(p, t, scan, level, s.t, opt, &JtJ, &Jtr);
      if (corr < -0.5) return s;
      if (corr < last) {  // the step overshot: back halfway
        s.t = 0.5 * (s.t + last_t);
        continue;
      }
      last = corr;
      last_t = s.t;
      JtJ += lambda * Eigen::Matrix2d::Identity();
      Jtr += lambda * s.t;
      const Eigen::Vector2d step = -JtJ.ldlt().solve(Jtr);
      s.t += step;
      if (s.t.norm() > opt.max_slide_mm) s.t *= opt.max_slide_mm / s.t.norm();
      if (step.norm() < kStillMm) break;
    }
  }
  s.after = correlate(p, t, scan, fine, s.t, opt, nullptr, nullptr);
  return s;
}

// The rotation taking unit vector a onto unit vector b about their common normal.
Eigen::Matrix3d turn(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
}

struct EntrySlide {
  Eigen::Vector3d point;
  double slide_mm = 0, before = 0, after = 0;
  bool tried = false;
  TextureSlideOutcome outcome = TextureSlideOutcome::NotLooked;
};

// `nearby_triangle`: a triangle of the scan near the entry (the last entry's, in and out; −1 for none).
EntrySlide slide_entry(const ReferencePatch& p, const ScanView& scan, int vertex,
                       const std::vector<int>& neighbours, const RowMatrixX3f& ref_positions,
                       const Eigen::MatrixX3d& matched, const std::vector<std::uint8_t>& present,
                       const TextureSlideOptions& opt, int* nearby_triangle) {
  EntrySlide e;
  e.outcome = TextureSlideOutcome::NoFrame;
  e.point = matched.row(vertex).transpose();
  TargetFrame t;
  t.point = e.point;
  // The last entry's triangle bounds the search (the same hit whatever the hint: closest_point.h).
  t.hit = scan.bvh->closest_with_hint(e.point.cast<float>(), *nearby_triangle);
  if (t.hit.triangle < 0) return e;
  *nearby_triangle = t.hit.triangle;
  const Eigen::Vector3d n = scan.normal_at(t.hit);
  if (n.squaredNorm() == 0) return e;
  t.basis = turn(p.normal, n) * p.basis;
  UvMap uv;
  const auto& T = *scan.scan.triangles;
  if (!local_uv_map(scan, {T(t.hit.triangle, 0), T(t.hit.triangle, 1), T(t.hit.triangle, 2)}, e.point,
                    t.basis, opt.levels.back().window_mm * std::sqrt(2.0) + 0.5, &uv))
    return e;
  t.to_uv = uv.map;
  t.uv = scan.uv_at(t.hit);  // the texture point under the entry
  t.stretch = local_stretch(p, t, neighbours, ref_positions, matched, present);
  e.tried = true;
  const Slide s = solve_slide(p, t, scan, opt);
  e.before = s.before;
  e.after = s.after;
  e.outcome =
      s.after < opt.min_correlation ? TextureSlideOutcome::Uncorrelated : TextureSlideOutcome::NotBetter;
  if (!(s.after >= opt.min_correlation && s.after > s.before)) return e;
  e.outcome = TextureSlideOutcome::OffTexture;
  // The matched point is where the scan carries the texture point found.
  Eigen::Vector3d found;
  double texel_area;
  int triangle;
  if (!scan.locator->locate(t.uv + t.to_uv * s.t, &found, &texel_area, &triangle)) return e;
  e.point = found;
  e.slide_mm = (e.point - matched.row(vertex).transpose()).norm();
  e.outcome = TextureSlideOutcome::Slid;
  return e;
}

// The vertices within `rings` rings of each vertex (itself excluded).
std::vector<std::vector<int>> ring_neighbours(const RowMatrixX3i& triangles, Eigen::Index V, int rings) {
  const auto one = vertex_neighbours(triangles, V);
  std::vector<std::vector<int>> out(V);
  std::vector<int> mark(V, -1);
  for (Eigen::Index v = 0; v < V; ++v) {
    std::vector<int> frontier{static_cast<int>(v)};
    mark[v] = static_cast<int>(v);
    for (int r = 0; r < rings; ++r) {
      std::vector<int> next;
      for (int a : frontier)
        for (int b : one[a])
          if (mark[b] != v) mark[b] = static_cast<int>(v), next.push_back(b), out[v].push_back(b);
      frontier = std::move(next);
    }
  }
  return out;
}

// Sorts `vertices` along a Z-order curve through their positions (cells of one unit: a millimetre in the
// head frame): vertices near each other in space end up near each other in the list.
void order_along_space(const RowMatrixX3f& positions, std::vector<int>* vertices) {
  if (vertices->empty()) return;
  Eigen::RowVector3f lo = positions.row(vertices->front());
  for (int v : *vertices) lo = lo.cwiseMin(positions.row(v));
  // Every third bit of a 21-bit cell index, for each axis: 2 km of cells.
  auto spread = [](std::uint64_t x) {
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
  };
  std::vector<std::pair<std::uint64_t, int>> keyed;
  keyed.reserve(vertices->size());
  for (int v : *vertices) {
    const Eigen::RowVector3f c = positions.row(v) - lo;  // mm, ≥ 0
    auto cell = [&](int a) { return static_cast<std::uint64_t>(c[a] > 0 ? std::min(c[a], 2.0e6f) : 0.0f); };
    keyed.emplace_back(spread(cell(0)) | spread(cell(1)) << 1 | spread(cell(2)) << 2, v);
  }
  std::sort(keyed.begin(), keyed.end());
  for (size_t i = 0; i < keyed.size(); ++i) (*vertices)[i] = keyed[i].second;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// The kept slides into `matched`, and what became of every entry into `result` (its per-viseme lists sized).
void record_slides(const std::vector<std::vector<EntrySlide>>& slides, MatchedVisemes* matched,
                   TextureSlideResult* out) {
  TextureSlideResult& result = *out;
  const int d = static_cast<int>(slides.size());
  for (int j = 0; j < d; ++j) {
    const Eigen::Index V = static_cast<Eigen::Index>(slides[j].size());
    double sq = 0;
    std::vector<double> before, after;
    for (Eigen::Index v = 0; v < V; ++v) {
      const EntrySlide& e = slides[j][v];
      result.outcome[j][v] = e.outcome;
      if (e.tried)
        result.correlation[j][v] =
            static_cast<float>(e.outcome == TextureSlideOutcome::Slid ? e.after : e.before);
      result.tried[j] += e.tried;
      if (e.outcome != TextureSlideOutcome::Slid) continue;
      ++result.kept[j];
      sq += e.slide_mm * e.slide_mm;
      before.push_back(e.before);
      after.push_back(e.after);
      matched->positions[j].row(v) = e.point.transpose();
    }
    result.slide_rms_mm[j] = result.kept[j] > 0 ? std::sqrt(sq / static_cast<double>(result.kept[j])) : 0;
    result.median_correlation_before[j] = median(before);
    result.median_correlation_after[j] = median(after);
  }
}

}  // namespace

struct TextureSlider::Views {
  std::vector<ScanView> scans;
  int reference = -1;
  std::vector<std::vector<int>> neighbours;  // the reference's, within stretch_rings
};

TextureSlider::TextureSlider(const std::vector<TexturedScan>& scans, int reference,
                             const TextureSlideOptions& options, int threads)
    : options_(options), views_(std::make_unique<Views>()) {
  const int d = static_cast<int>(scans.size());
  if (!options.enabled || options.levels.empty() || reference < 0 || reference >= d) return;
  views_->scans.resize(d);
  // Each worker takes every workers-th scan, with scratch images of its own.
  const int workers = std::min(d, resolve_thread_count(threads));
  parallel_for(workers, threads, [&](int worker) {
    BlurScratch scratch;
    for (int j = worker; j < d; j += workers) views_->scans[j] = view_of(scans[j], options, &scratch);
  });
  if (!views_->scans[reference].usable) return;
  views_->reference = reference;
  views_->neighbours =
      ring_neighbours(*scans[reference].triangles, scans[reference].positions->rows(), options.stretch_rings);
}

TextureSlider::~TextureSlider() = default;

bool TextureSlider::usable() const {
  return views_->reference >= 0;
}

TextureSlideResult TextureSlider::slide(MatchedVisemes* matched, const std::vector<std::uint8_t>* skip,
                                        int threads) const {
  const int d = static_cast<int>(matched->positions.size());
  const Eigen::Index V = static_cast<Eigen::Index>(matched->coordinates.size());
  TextureSlideResult result;
  result.outcome.assign(d, std::vector<TextureSlideOutcome>(V, TextureSlideOutcome::NotLooked));
  result.correlation.assign(d, std::vector<float>(V, std::numeric_limits<float>::quiet_NaN()));
  result.tried.assign(d, 0);
  result.kept.assign(d, 0);
  result.left_out.assign(d, 0);
  result.slide_rms_mm.assign(d, 0);
  result.median_correlation_before.assign(d, 0);
  result.median_correlation_after.assign(d, 0);
  if (!usable()) return result;
  const int reference = views_->reference;
  const std::vector<ScanView>& views = views_->scans;
  if (static_cast<int>(views.size()) != d || views[reference].scan.positions->rows() != V)
    throw Error("texture slide: the matched visemes (" + std::to_string(d) + " × " + std::to_string(V) +
                " vertices) are not those of the scans it was given (" + std::to_string(views.size()) +
                " × " + std::to_string(views[reference].scan.positions->rows()) + ")");
  const ScanView& ref = views[reference];
  const RowMatrixX3f& ref_positions = *ref.scan.positions;
  auto looked_at = [&](int j, Eigen::Index v) {
    return j != reference && views[j].usable && matched->present[j][v];
  };

  // The entries in blocks of vertices near each other on the reference, and within a block one scan after
  // the other: a block's patches then read one small region of each scan's textures, which stays in cache
  // (a scan's vertices come in no order, and entry after entry in that order read textures from all over
  // 15 scans' 3 levels: 190 MB at 1024²). Each entry's slide depends on its own inputs alone, so neither the
  // blocks nor the thread count change the result.
  std::vector<int> work;
  for (Eigen::Index v = 0; v < V; ++v) {
    if ((skip && (*skip)[v]) || (!matched->on_rim.empty() && matched->on_rim[v])) continue;
    bool any = false;
    for (int j = 0; j < d; ++j) any |= looked_at(j, static_cast<int>(v));
    if (any) work.push_back(static_cast<int>(v));
  }
  order_along_space(ref_positions, &work);
  std::vector<std::vector<EntrySlide>> slides(d, std::vector<EntrySlide>(V));
  constexpr int kBlock = 64;  // vertices: their patches a few hundred kB
  const int blocks = static_cast<int>((work.size() + kBlock - 1) / kBlock);
  parallel_for(blocks, threads, [&](int block) {
    const size_t begin = static_cast<size_t>(block) * kBlock, end = std::min(work.size(), begin + kBlock);
    std::vector<ReferencePatch> patches;
    patches.reserve(end - begin);
    for (size_t i = begin; i < end; ++i) patches.push_back(reference_patch(ref, work[i], options_));
    for (int j = 0; j < d; ++j) {
      int nearby_triangle = -1;  // the block's entries lie near each other on each scan too
      for (size_t i = begin; i < end; ++i) {
        const int v = work[i];
        const ReferencePatch& p = patches[i - begin];
        if (!looked_at(j, v)) continue;
        if (!p.valid) {
          slides[j][v].outcome = TextureSlideOutcome::NoReferencePatch;
          continue;
        }
        slides[j][v] = slide_entry(p, views[j], v, views_->neighbours[v], ref_positions,
                                   matched->positions[j], matched->present[j], options_, &nearby_triangle);
      }
    }
  });
  record_slides(slides, matched, &result);
  return result;
}

void drop_uncorrelated(const TextureSlideOptions& options, TextureSlideResult* slid,
                       MatchedVisemes* matched) {
  const size_t d = std::min(slid->outcome.size(), matched->present.size());
  slid->left_out.assign(slid->outcome.size(), 0);
  if (!options.drop_uncorrelated) return;
  for (size_t j = 0; j < d; ++j)
    for (size_t v = 0; v < slid->outcome[j].size() && v < matched->present[j].size(); ++v) {
      const bool inner_lip = v < matched->inner_lip.size() && matched->inner_lip[v];
      // `correlation` holds the entry's own where it was not slid: below the threshold, it never matched.
      if (inner_lip || !matched->present[j][v] || slid->outcome[j][v] != TextureSlideOutcome::Uncorrelated ||
          !(slid->correlation[j][v] < options.min_correlation))
        continue;
      matched->present[j][v] = 0;
      ++slid->left_out[j];
    }
}

}  // namespace dh
