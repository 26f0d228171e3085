#include "synth/marker_layout.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include "common/error.h"
#include "synth/face_geometry.h"
#include "synth/random.h"

namespace dh {

using namespace synth;

namespace {

// Sign of x on the side ICT calls "_L" (the side mouthSmile_L moves).
float left_side_sign(const FaceBasis& face) {
  const int k = face.shape_index("mouthSmile_L");
  if (k < 0) return -1.0f;
  double s = 0;
  for (int v = 0; v < face.vertex_count(); ++v) s += face.neutral(v, 0) * face.deltas[k].row(v).norm();
  return s >= 0 ? 1.0f : -1.0f;
}

struct Polyline {
  std::vector<Eigen::Vector3d> points;
  std::vector<double> cumulative;  // arc length at each point
  explicit Polyline(std::vector<Eigen::Vector3d> p) : points(std::move(p)) {
    cumulative.push_back(0);
    for (std::size_t i = 1; i < points.size(); ++i)
      cumulative.push_back(cumulative.back() + (points[i] - points[i - 1]).norm());
  }
  double length() const { return cumulative.back(); }
  // Segment index and local parameter at arc-length fraction s in [0, 1].
  std::pair<int, double> at(double s) const {
    const double target = s * length();
    std::size_t i = 1;
    while (i + 1 < points.size() && cumulative[i] < target) ++i;
    const double seg = cumulative[i] - cumulative[i - 1];
    return {static_cast<int>(i - 1), seg > 0 ? std::clamp((target - cumulative[i - 1]) / seg, 0.0, 1.0) : 0.0};
  }
  Eigen::Vector3d point(double s) const {
    const auto [i, u] = at(s);
    return (1 - u) * points[i] + u * points[i + 1];
  }
};

// Distance from 2-D point p to the closed polygon, negative inside.
double signed_polygon_distance(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  double d = std::numeric_limits<double>::infinity();
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d a = poly[j], b = poly[i], ab = b - a;
    const double u = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    d = std::min(d, (a + u * ab - p).norm());
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < a.x() + (p.y() - a.y()) / (b.y() - a.y()) * ab.x())
      inside = !inside;
  }
  return inside ? -d : d;
}

}  // namespace

const char* region_name(MarkerRegion region) {
  switch (region) {
    case MarkerRegion::Head: return "head";
    case MarkerRegion::Face: return "face";
    case MarkerRegion::LipUpperOuter: return "lip_upper_outer";
    case MarkerRegion::LipLowerOuter: return "lip_lower_outer";
    case MarkerRegion::LipUpperInner: return "lip_upper_inner";
    case MarkerRegion::LipLowerInner: return "lip_lower_inner";
  }
  return "?";
}

const LipLandmarks& ict_lip_landmarks() {
  static const LipLandmarks lips{
      .upper_outer = {5708, 5695, 2081, 0, 4275, 6200, 6213},   // iBUG 48 … 54
      .lower_outer = {5708, 5841, 5957, 5518, 6461, 6346, 6213},  // iBUG 48, 59 … 55, 54
      .inner_corner_left = 5702,                                  // iBUG 60
      .inner_corner_right = 6207,                                 // iBUG 64
      .inner_upper_mid = 5533,                                    // iBUG 62
      .inner_lower_mid = 5517,                                    // iBUG 66
  };
  return lips;
}

const std::vector<int>& ict_brow_landmarks() {
  static const std::vector<int> brows{268, 493, 1914, 2044, 1401, 3615, 4240, 4114, 2734, 2509};
  return brows;
}

std::vector<int> MarkerLayout::head_markers() const {
  std::vector<int> h;
  for (int i = 0; i < marker_count(); ++i)
    if (regions[i] == MarkerRegion::Head) h.push_back(i);
  return h;
}

std::vector<int> MarkerLayout::lip_markers() const {
  std::vector<int> h;
  for (int i = 0; i < marker_count(); ++i)
    if (is_lip(regions[i])) h.push_back(i);
  return h;
}

RowMatrixXf MarkerLayout::positions(const RowMatrixXf& weights) const {
  const int N = marker_count(), S = static_cast<int>(deltas.size());
  RowMatrixXf basis(S, 3 * N);
  for (int k = 0; k < S; ++k) basis.row(k) = Eigen::Map<const Eigen::RowVectorXf>(deltas[k].data(), 3 * N);
  RowMatrixXf p = weights.leftCols(S) * basis;
  p.rowwise() += Eigen::Map<const Eigen::RowVectorXf>(neutral.data(), 3 * N);
  return p;
}

namespace {

// The layout under construction: the face, what every placement step needs of it, and the markers so far.
struct LayoutBuilder {
  const FaceBasis& face;
  const MarkerLayoutOptions& options;
  Eigen::VectorXf motion;                      // V: largest displacement over the shapes (mm)
  std::vector<std::vector<int>> incident;      // vertex -> triangles
  MarkerLayout layout;
  std::vector<SurfaceLocation> locations;      // one per marker so far

  LayoutBuilder(const FaceBasis& f, const MarkerLayoutOptions& o)
      : face(f), options(o), motion(f.max_displacement()), incident(vertex_triangles(f.triangles, f.vertex_count())) {}

  void add(const std::string& label, MarkerRegion region, const SurfaceLocation& loc) {
    if (loc.triangle < 0) throw Error("marker layout: no surface location for " + label);
    layout.labels.push_back(label);
    layout.regions.push_back(region);
    locations.push_back(loc);
  }
  SurfaceLocation vertex_location(int v) const {
    SurfaceLocation loc;
    loc.triangle = incident[v].front();
    for (int j = 0; j < 3; ++j) loc.bary[j] = face.triangles(loc.triangle, j) == v ? 1.0f : 0.0f;
    return loc;
  }
  Eigen::Vector3d position_of(const SurfaceLocation& loc) const {
    return face.surface_point(face.neutral, loc.triangle, loc.bary).cast<double>();
  }
};

std::string numbered(const char* prefix, int i, int digits = 2) {
  char label[32];
  std::snprintf(label, sizeof label, "%s%0*d", prefix, digits, i);
  return label;
}

// Outer lip contours: the vermilion border through the landmarks, projected on the surface.
void place_outer_contour_markers(LayoutBuilder& b) {
  const LipLandmarks& lips = ict_lip_landmarks();
  auto outer = [&](const std::vector<int>& landmarks, int count, bool corners, MarkerRegion region,
                   const char* prefix) {
    std::vector<Eigen::Vector3d> pts;
    for (int v : landmarks) pts.push_back(b.face.neutral.row(v).cast<double>().transpose());
    const Polyline line(pts);
    for (int i = 0; i < count; ++i) {
      const double s = corners ? static_cast<double>(i) / (count - 1) : (i + 1.0) / (count + 1);
      b.add(numbered(prefix, i + 1), region, closest_location(b.face.neutral, b.face.triangles, line.point(s)));
    }
  };
  outer(lips.upper_outer, b.options.upper_outer, true, MarkerRegion::LipUpperOuter, "LIP_UO");
  outer(lips.lower_outer, b.options.lower_outer, false, MarkerRegion::LipLowerOuter, "LIP_LO");
}

// Inner lip contours: just inside the edge of the mouth opening, on the boundary triangles, so each sits on
// its own lip. Labelled left (x < 0) to right like the outer ones.
void place_inner_contour_markers(LayoutBuilder& b, const MouthOpening& mouth) {
  const BoundaryLoop& loop = *mouth.loop;
  const int n = static_cast<int>(loop.vertices.size());
  auto inner = [&](const std::vector<int>& along, bool left_to_right, int count, MarkerRegion region,
                   const char* prefix) {
    std::vector<Eigen::Vector3d> pts;
    for (int i : along) pts.push_back(b.face.neutral.row(loop.vertices[i]).cast<double>().transpose());
    const Polyline line(pts);
    std::vector<SurfaceLocation> found;
    for (int i = 0; i < count; ++i) {
      const auto [seg, u] = line.at((i + 1.0) / (count + 1));
      const int a = loop.vertices[along[seg]];
      const int f = loop.edge_triangles[along[seg]];  // edge along[seg] -> along[seg]+1 in loop order
      SurfaceLocation loc;
      loc.triangle = f;
      constexpr float kInward = 0.35f;  // fraction of the way towards the triangle's third corner
      for (int j = 0; j < 3; ++j) {
        const int v = b.face.triangles(f, j);
        loc.bary[j] = v == a ? (1 - kInward) * (1 - u) : (v == loop.vertices[(along[seg] + 1) % n] ? (1 - kInward) * u : kInward);
      }
      found.push_back(loc);
    }
    if (!left_to_right) std::reverse(found.begin(), found.end());
    for (int i = 0; i < count; ++i) b.add(numbered(prefix, i + 1), region, found[i]);
  };
  inner(mouth.upper, mouth.upper_runs_left_to_right, b.options.upper_inner, MarkerRegion::LipUpperInner, "LIP_UI");
  inner(mouth.lower, !mouth.upper_runs_left_to_right, b.options.lower_inner, MarkerRegion::LipLowerInner, "LIP_LI");
}

// Rigid head markers, by farthest-point sampling from the forehead centre over the part no mouth shape moves.
// Eyes and brows are avoided: in real speech they move. Spread matters: with 0.2 mm noise the rotation of one
// frame is only as good as the markers are far apart. `HeadPlacement::Forehead` keeps to the forehead above
// the brows (what many capture set-ups have: a few markers on a headband or the forehead only).
void place_head_markers(LayoutBuilder& b) {
  static const int eye_landmarks[] = {1507, 1542, 1537, 1528, 1518, 1511, 3742, 3751, 3756, 3721, 3725, 3732};
  const FaceBasis& face = b.face;
  float brow_top = -std::numeric_limits<float>::infinity();
  for (int e : ict_brow_landmarks()) brow_top = std::max(brow_top, face.neutral(e, 1));
  const bool forehead_only = b.options.head_placement == HeadPlacement::Forehead;
  std::vector<int> candidates;
  for (int v = 0; v < face.vertex_count(); ++v) {
    const Eigen::Vector3f p = face.neutral.row(v);
    if (b.motion[v] > b.options.head_max_motion_mm || p.y() < 20 || p.z() < -10 || b.incident[v].empty()) continue;
    if (forehead_only && (p.y() < brow_top + 10 || std::abs(p.x()) > 35)) continue;
    bool near_feature = false;
    for (int e : eye_landmarks) near_feature = near_feature || (face.neutral.row(e) - p.transpose()).norm() < 18;
    for (int e : ict_brow_landmarks()) near_feature = near_feature || (face.neutral.row(e) - p.transpose()).norm() < 12;
    if (!near_feature) candidates.push_back(v);
  }
  if (static_cast<int>(candidates.size()) < b.options.head) throw Error("marker layout: too few rigid face vertices");
  std::vector<int> chosen{*std::min_element(candidates.begin(), candidates.end(), [&](int x, int y) {
    auto score = [&](int v) { return std::abs(face.neutral(v, 0)) + std::abs(face.neutral(v, 1) - 90.0f) - face.neutral(v, 2); };
    return score(x) < score(y);
  })};
  std::vector<float> dist(candidates.size(), std::numeric_limits<float>::infinity());
  while (static_cast<int>(chosen.size()) < b.options.head) {
    std::size_t best = 0;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      dist[c] = std::min(dist[c], (face.neutral.row(candidates[c]) - face.neutral.row(chosen.back())).norm());
      if (dist[c] > dist[best]) best = c;
    }
    chosen.push_back(candidates[best]);
  }
  std::sort(chosen.begin(), chosen.end(), [&](int x, int y) {
    const float rx = std::round(face.neutral(x, 1) / 10.0f), ry = std::round(face.neutral(y, 1) / 10.0f);
    return rx != ry ? rx > ry : face.neutral(x, 0) < face.neutral(y, 0);
  });
  for (int k = 0; k < b.options.head; ++k) b.add(numbered("HEAD", k + 1), MarkerRegion::Head, b.vertex_location(chosen[k]));
}

// Weighted farthest-point sampling of `count` surface points over the triangles `region` (uniform by area):
// each step takes the candidate with the largest (distance to every marker so far) × weight, so markers are
// denser where the weight is high. `weight_of` maps a candidate's interpolated motion (mm) to its weight.
template <class Weight>
std::vector<SurfaceLocation> farthest_surface_points(const LayoutBuilder& b, const std::vector<int>& region,
                                                     int count, Rng& rng, Weight&& weight_of) {
  const FaceBasis& face = b.face;
  const Eigen::VectorXd areas = triangle_areas(face.neutral, face.triangles);
  std::vector<double> cumulative;
  double total = 0;
  for (int f : region) cumulative.push_back(total += areas[f]);
  const int n = b.options.candidate_points;
  std::vector<SurfaceLocation> candidates(n);
  std::vector<Eigen::Vector3d> cand_pos(n);
  std::vector<double> weight(n), dmin(n, std::numeric_limits<double>::infinity());
  for (int i = 0; i < n; ++i) {
    const double r = rng.uniform() * total;
    const int f = region[std::lower_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin()];
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    candidates[i] = {f, Eigen::Vector3f(static_cast<float>(1 - u - v), static_cast<float>(u), static_cast<float>(v))};
    cand_pos[i] = b.position_of(candidates[i]);
    float m = 0;
    for (int j = 0; j < 3; ++j) m += candidates[i].bary[j] * b.motion[face.triangles(f, j)];
    weight[i] = weight_of(m);
  }
  auto update = [&](const Eigen::Vector3d& p) {
    for (int i = 0; i < n; ++i) dmin[i] = std::min(dmin[i], (cand_pos[i] - p).norm());
  };
  for (const auto& loc : b.locations) update(b.position_of(loc));
  std::vector<SurfaceLocation> chosen;
  for (int k = 0; k < count; ++k) {
    int best = 0;
    for (int i = 1; i < n; ++i)
      if (dmin[i] * weight[i] > dmin[best] * weight[best]) best = i;
    chosen.push_back(candidates[best]);
    update(cand_pos[best]);
  }
  return chosen;
}

// The lips' area in the frontal projection: the polygon through the outer lip landmarks.
std::vector<Eigen::Vector2d> lip_polygon(const FaceBasis& face) {
  const LipLandmarks& lips = ict_lip_landmarks();
  std::vector<Eigen::Vector2d> polygon;
  for (int v : lips.upper_outer) polygon.emplace_back(face.neutral(v, 0), face.neutral(v, 1));
  for (auto it = lips.lower_outer.rbegin() + 1; it + 1 != lips.lower_outer.rend(); ++it)
    polygon.emplace_back(face.neutral(*it, 0), face.neutral(*it, 1));
  return polygon;
}

// Lip markers spread over the lips' most moving skin, at random points inside triangles, none placed on
// purpose along a contour (`LipPlacement::Spread`): the front-facing lip triangles within 4 mm of the lip
// polygon and at least `lip_rim_clearance_mm` from the mouth opening (paint stays on the dry lip), weighted
// farthest-point sampling with the weight growing with the motion. Upper or lower by the nearer lip landmark;
// "inner" (the occlusion model hides those most) within 2 mm of that clearance.
void place_spread_lip_markers(LayoutBuilder& b, const MouthOpening& mouth) {
  const FaceBasis& face = b.face;
  const std::vector<Eigen::Vector2d> polygon = lip_polygon(face);
  const RowMatrixX3f normals = triangle_normals(face.neutral, face.triangles);
  std::vector<int> upper_rim, lower_rim;
  for (int i : mouth.upper) upper_rim.push_back(mouth.loop->vertices[i]);
  for (int i : mouth.lower) lower_rim.push_back(mouth.loop->vertices[i]);
  auto rim_distance = [&](const Eigen::Vector3d& p) {
    double d = std::numeric_limits<double>::infinity();
    for (const auto* rim : {&upper_rim, &lower_rim})
      for (int v : *rim) d = std::min(d, (face.neutral.row(v).cast<double>().transpose() - p).norm());
    return d;
  };
  std::vector<int> region;
  for (int f = 0; f < face.triangle_count(); ++f) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int j = 0; j < 3; ++j) c += face.neutral.row(face.triangles(f, j)).cast<double>().transpose() / 3.0;
    if (normals(f, 2) >= 0.3f && signed_polygon_distance(polygon, c.head<2>()) < 4.0 &&
        rim_distance(c) >= b.options.lip_rim_clearance_mm)
      region.push_back(f);
  }
  if (region.empty()) throw Error("marker layout: no lip area found");
  const MarkerLayoutOptions& o = b.options;
  const int count = o.upper_outer + o.lower_outer + o.upper_inner + o.lower_inner;
  Rng rng(0x5EED, "lip markers");  // fixed, like the face markers
  const std::vector<SurfaceLocation> chosen =
      farthest_surface_points(b, region, count, rng, [&](float m) { return std::pow(m + 3.0, o.density_exponent); });
  const LipLandmarks& lips = ict_lip_landmarks();
  auto nearest = [&](const Eigen::Vector3d& p, std::initializer_list<const std::vector<int>*> sets) {
    double d = std::numeric_limits<double>::infinity();
    for (const auto* set : sets)
      for (int v : *set) d = std::min(d, (face.neutral.row(v).cast<double>().transpose() - p).norm());
    return d;
  };
  std::vector<std::pair<Eigen::Vector3d, MarkerRegion>> placed;
  for (const auto& loc : chosen) {
    const Eigen::Vector3d p = b.position_of(loc);
    const bool upper = nearest(p, {&lips.upper_outer, &upper_rim}) < nearest(p, {&lips.lower_outer, &lower_rim});
    const bool inner = rim_distance(p) < b.options.lip_rim_clearance_mm + 2.0;
    placed.emplace_back(p, upper ? (inner ? MarkerRegion::LipUpperInner : MarkerRegion::LipUpperOuter)
                                 : (inner ? MarkerRegion::LipLowerInner : MarkerRegion::LipLowerOuter));
  }
  std::vector<int> order(chosen.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int x, int y) {  // upper lip first, then left to right
    const bool ux = placed[x].second == MarkerRegion::LipUpperOuter || placed[x].second == MarkerRegion::LipUpperInner;
    const bool uy = placed[y].second == MarkerRegion::LipUpperOuter || placed[y].second == MarkerRegion::LipUpperInner;
    return ux != uy ? ux : placed[x].first.x() < placed[y].first.x();
  });
  for (int k = 0; k < count; ++k) b.add(numbered("LIP", k + 1), placed[order[k]].second, chosen[order[k]]);
}

// Face markers: weighted farthest-point sampling over the moving, front-facing face outside the lips.
void place_face_markers(LayoutBuilder& b) {
  const FaceBasis& face = b.face;
  const std::vector<Eigen::Vector2d> polygon = lip_polygon(face);
  const RowMatrixX3f normals = triangle_normals(face.neutral, face.triangles);
  std::vector<int> region;
  for (int f = 0; f < face.triangle_count(); ++f) {
    bool moving = true;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int j = 0; j < 3; ++j) {
      moving = moving && b.motion[face.triangles(f, j)] >= b.options.min_motion_mm;
      c += face.neutral.row(face.triangles(f, j)).cast<double>().transpose() / 3.0;
    }
    if (!moving || normals(f, 2) < 0.3f) continue;
    if (signed_polygon_distance(polygon, c.head<2>()) < 4.0) continue;  // the lips have their own markers
    if (c.y() > 20.0) continue;  // below the eyes: what speech moves
    region.push_back(f);
  }
  if (region.empty()) throw Error("marker layout: no moving face area found");
  Rng rng(0x5EED, "marker layout");  // fixed: the layout is the talker's paint, not the seed's
  std::vector<SurfaceLocation> chosen = farthest_surface_points(
      b, region, b.options.face, rng, [&](float m) { return std::pow(m + 3.0, b.options.density_exponent); });
  // Label top to bottom, then left to right, so neighbouring numbers are neighbours on the face.
  std::sort(chosen.begin(), chosen.end(), [&](const SurfaceLocation& x, const SurfaceLocation& y) {
    const Eigen::Vector3d px = b.position_of(x), py = b.position_of(y);
    const double rx = std::round(px.y() / 8.0), ry = std::round(py.y() / 8.0);
    return rx != ry ? rx > ry : px.x() < py.x();
  });
  for (int k = 0; k < b.options.face; ++k) b.add(numbered("FACE", k + 1, 3), MarkerRegion::Face, chosen[k]);
}

// Per-marker basis: each marker's neutral position and shape deltas, evaluated at its surface location.
void evaluate_marker_basis(LayoutBuilder& b) {
  MarkerLayout& layout = b.layout;
  const int N = layout.marker_count(), S = b.face.shape_count();
  layout.triangles.resize(N);
  layout.barycentrics.resize(N, 3);
  layout.neutral.resize(N, 3);
  layout.max_displacement.resize(N);
  layout.deltas.assign(S, RowMatrixX3f(N, 3));
  for (int i = 0; i < N; ++i) {
    const SurfaceLocation& loc = b.locations[i];
    layout.triangles[i] = loc.triangle;
    layout.barycentrics.row(i) = loc.bary.transpose();
    layout.neutral.row(i) = b.face.surface_point(b.face.neutral, loc.triangle, loc.bary).transpose();
    float m = 0;
    for (int k = 0; k < S; ++k) {
      layout.deltas[k].row(i) = b.face.surface_point(b.face.deltas[k], loc.triangle, loc.bary).transpose();
      m = std::max(m, layout.deltas[k].row(i).norm());
    }
    layout.max_displacement[i] = m;
  }
}

}  // namespace

MarkerLayout make_marker_layout(const FaceBasis& face, const MarkerLayoutOptions& options) {
  for (int v : ict_lip_landmarks().upper_outer)
    if (v >= face.vertex_count())
      throw Error("marker layout: the face basis is not the ICT face area (lip landmark out of range)");
  LayoutBuilder b(face, options);
  b.layout.left_sign = left_side_sign(face);
  const auto loops = boundary_loops(face.triangles, face.vertex_count());
  const LipLandmarks& lips = ict_lip_landmarks();
  const MouthOpening mouth = find_mouth_opening(face.neutral, loops, face.neutral.row(lips.inner_corner_left).transpose(),
                                                face.neutral.row(lips.inner_corner_right).transpose());
  if (!mouth.loop) throw Error("marker layout: the ICT face has no mouth-opening boundary near the inner lip corners");
  if (options.lip_placement == LipPlacement::Contour) {
    place_outer_contour_markers(b);
    place_inner_contour_markers(b, mouth);
    place_head_markers(b);
  } else {
    // Head markers first: the lips' farthest-point sampling then keeps its distance from them too (none
    // are near), exactly as the face markers do from every marker placed before them.
    place_head_markers(b);
    place_spread_lip_markers(b, mouth);
  }
  place_face_markers(b);
  evaluate_marker_basis(b);
  return std::move(b.layout);
}

}  // namespace dh
