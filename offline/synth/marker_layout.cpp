#include "synth/marker_layout.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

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

MarkerLayout make_marker_layout(const FaceBasis& face, const MarkerLayoutOptions& options) {
  const int V = face.vertex_count();
  const LipLandmarks& lips = ict_lip_landmarks();
  for (int v : lips.upper_outer)
    if (v >= V) throw Error("marker layout: the face basis is not the ICT face area (lip landmark out of range)");
  const Eigen::VectorXf motion = face.max_displacement();
  const auto incident = vertex_triangles(face.triangles, V);

  MarkerLayout layout;
  layout.left_sign = left_side_sign(face);
  std::vector<SurfaceLocation> locations;
  auto add = [&](const std::string& label, MarkerRegion region, const SurfaceLocation& loc) {
    if (loc.triangle < 0) throw Error("marker layout: no surface location for " + label);
    layout.labels.push_back(label);
    layout.regions.push_back(region);
    locations.push_back(loc);
  };
  auto vertex_location = [&](int v) {
    SurfaceLocation loc;
    loc.triangle = incident[v].front();
    for (int j = 0; j < 3; ++j) loc.bary[j] = face.triangles(loc.triangle, j) == v ? 1.0f : 0.0f;
    return loc;
  };
  char label[32];

  // --- Outer lip contours: the vermilion border through the landmarks, projected on the surface.
  auto outer = [&](const std::vector<int>& landmarks, int count, bool corners, MarkerRegion region,
                   const char* prefix) {
    std::vector<Eigen::Vector3d> pts;
    for (int v : landmarks) pts.push_back(face.neutral.row(v).cast<double>().transpose());
    const Polyline line(pts);
    for (int i = 0; i < count; ++i) {
      const double s = corners ? static_cast<double>(i) / (count - 1) : (i + 1.0) / (count + 1);
      std::snprintf(label, sizeof label, "%s%02d", prefix, i + 1);
      add(label, region, closest_location(face.neutral, face.triangles, line.point(s)));
    }
  };
  outer(lips.upper_outer, options.upper_outer, true, MarkerRegion::LipUpperOuter, "LIP_UO");
  outer(lips.lower_outer, options.lower_outer, false, MarkerRegion::LipLowerOuter, "LIP_LO");

  // --- Inner lip contours: just inside the edge of the mouth opening (the face's boundary loop through the
  // inner lip landmarks), on the boundary triangles, so each sits on its own lip.
  const auto loops = boundary_loops(face.triangles, V);
  // The mouth opening: the boundary loop passing nearest to the inner lip corners (landmarks 60, 64).
  const BoundaryLoop* mouth = nullptr;
  auto nearest_on = [&](const BoundaryLoop& loop, int landmark, double* distance) {
    int best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (int i = 0; i < static_cast<int>(loop.vertices.size()); ++i) {
      const double dd = (face.neutral.row(loop.vertices[i]) - face.neutral.row(landmark)).norm();
      if (dd < best_d) best_d = dd, best = i;
    }
    if (distance) *distance = best_d;
    return best;
  };
  double mouth_distance = std::numeric_limits<double>::infinity();
  for (const auto& loop : loops) {
    double dd = 0;
    nearest_on(loop, lips.inner_corner_left, &dd);
    if (dd < mouth_distance) mouth_distance = dd, mouth = &loop;
  }
  if (!mouth || mouth_distance > 5.0)
    throw Error("marker layout: the ICT face has no mouth-opening boundary near the inner lip corners");
  const int n = static_cast<int>(mouth->vertices.size());
  const int left_corner = nearest_on(*mouth, lips.inner_corner_left, nullptr);
  const int right_corner = nearest_on(*mouth, lips.inner_corner_right, nullptr);
  if (left_corner == right_corner) throw Error("marker layout: the inner lip corners coincide on the mouth boundary");
  // The two boundary paths from corner to corner; the upper one has the larger mean y.
  auto path = [&](int from, int to) {
    std::vector<int> p;  // indices into the loop, following edge direction
    for (int i = from;; i = (i + 1) % n) {
      p.push_back(i);
      if (i == to) break;
    }
    return p;
  };
  std::vector<int> path_a = path(left_corner, right_corner), path_b = path(right_corner, left_corner);
  auto mean_y = [&](const std::vector<int>& p) {
    double y = 0;
    for (int i : p) y += face.neutral(mouth->vertices[i], 1);
    return y / p.size();
  };
  const bool a_upper = mean_y(path_a) > mean_y(path_b);
  auto inner = [&](const std::vector<int>& p, int count, MarkerRegion region, const char* prefix, bool reverse) {
    std::vector<Eigen::Vector3d> pts;
    for (int i : p) pts.push_back(face.neutral.row(mouth->vertices[i]).cast<double>().transpose());
    const Polyline line(pts);
    std::vector<SurfaceLocation> found;
    for (int i = 0; i < count; ++i) {
      const auto [seg, u] = line.at((i + 1.0) / (count + 1));
      const int a = mouth->vertices[p[seg]];
      const int f = mouth->edge_triangles[p[seg]];  // edge p[seg] -> p[seg]+1 in loop order
      SurfaceLocation loc;
      loc.triangle = f;
      constexpr float kInward = 0.35f;  // fraction of the way towards the triangle's third corner
      for (int j = 0; j < 3; ++j) {
        const int v = face.triangles(f, j);
        loc.bary[j] = v == a ? (1 - kInward) * (1 - u) : (v == mouth->vertices[(p[seg] + 1) % n] ? (1 - kInward) * u : kInward);
      }
      found.push_back(loc);
    }
    if (reverse) std::reverse(found.begin(), found.end());  // label left to right like the outer ones
    for (int i = 0; i < count; ++i) {
      std::snprintf(label, sizeof label, "%s%02d", prefix, i + 1);
      add(label, region, found[i]);
    }
  };
  // Label order left (x < 0) to right: a path that starts at the left corner already runs that way.
  inner(a_upper ? path_a : path_b, options.upper_inner, MarkerRegion::LipUpperInner, "LIP_UI", !a_upper);
  inner(a_upper ? path_b : path_a, options.lower_inner, MarkerRegion::LipLowerInner, "LIP_LI", a_upper);

  // --- Rigid head markers: spread as widely as the face allows over the part no mouth shape moves
  // (forehead, temples, nose bridge), by farthest-point sampling from the forehead centre. Eyes and brows
  // are avoided: in real speech they move. Spread matters: with 0.2 mm noise the rotation of one frame is
  // only as good as the markers are far apart.
  {
    static const int eye_landmarks[] = {1507, 1542, 1537, 1528, 1518, 1511, 3742, 3751, 3756, 3721, 3725, 3732};
    std::vector<int> candidates;
    for (int v = 0; v < V; ++v) {
      const Eigen::Vector3f p = face.neutral.row(v);
      if (motion[v] > options.head_max_motion_mm || p.y() < 20 || p.z() < -10 || incident[v].empty()) continue;
      bool near_feature = false;
      for (int e : eye_landmarks) near_feature = near_feature || (face.neutral.row(e) - p.transpose()).norm() < 18;
      for (int e : ict_brow_landmarks()) near_feature = near_feature || (face.neutral.row(e) - p.transpose()).norm() < 12;
      if (!near_feature) candidates.push_back(v);
    }
    if (static_cast<int>(candidates.size()) < options.head) throw Error("marker layout: too few rigid face vertices");
    std::vector<int> chosen{*std::min_element(candidates.begin(), candidates.end(), [&](int x, int y) {
      auto score = [&](int v) { return std::abs(face.neutral(v, 0)) + std::abs(face.neutral(v, 1) - 90.0f) - face.neutral(v, 2); };
      return score(x) < score(y);
    })};
    std::vector<float> dist(candidates.size(), std::numeric_limits<float>::infinity());
    while (static_cast<int>(chosen.size()) < options.head) {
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
    for (int k = 0; k < options.head; ++k) {
      std::snprintf(label, sizeof label, "HEAD%02d", k + 1);
      add(label, MarkerRegion::Head, vertex_location(chosen[k]));
    }
  }

  // --- Face markers: weighted farthest-point sampling over the moving, front-facing face outside the lips.
  std::vector<Eigen::Vector2d> lip_polygon;
  for (int v : lips.upper_outer) lip_polygon.emplace_back(face.neutral(v, 0), face.neutral(v, 1));
  for (auto it = lips.lower_outer.rbegin() + 1; it + 1 != lips.lower_outer.rend(); ++it)
    lip_polygon.emplace_back(face.neutral(*it, 0), face.neutral(*it, 1));
  const RowMatrixX3f normals = triangle_normals(face.neutral, face.triangles);
  const Eigen::VectorXd areas = triangle_areas(face.neutral, face.triangles);
  std::vector<int> region;
  std::vector<double> cumulative;
  double total = 0;
  for (int f = 0; f < face.triangle_count(); ++f) {
    bool moving = true;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int j = 0; j < 3; ++j) {
      moving = moving && motion[face.triangles(f, j)] >= options.min_motion_mm;
      c += face.neutral.row(face.triangles(f, j)).cast<double>().transpose() / 3.0;
    }
    if (!moving || normals(f, 2) < 0.3f) continue;
    if (signed_polygon_distance(lip_polygon, c.head<2>()) < 4.0) continue;  // the lips have their own markers
    if (c.y() > 20.0) continue;  // below the eyes: what speech moves
    region.push_back(f);
    total += areas[f];
    cumulative.push_back(total);
  }
  if (region.empty()) throw Error("marker layout: no moving face area found");
  Rng rng(0x5EED, "marker layout");  // fixed: the layout is the talker's paint, not the seed's
  std::vector<SurfaceLocation> candidates(options.candidate_points);
  std::vector<Eigen::Vector3d> cand_pos(options.candidate_points);
  std::vector<double> weight(options.candidate_points), dmin(options.candidate_points);
  auto position_of = [&](const SurfaceLocation& loc) -> Eigen::Vector3d {
    return face.surface_point(face.neutral, loc.triangle, loc.bary).cast<double>();
  };
  for (int i = 0; i < options.candidate_points; ++i) {
    const double r = rng.uniform() * total;
    const int f = region[std::lower_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin()];
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    candidates[i] = {f, Eigen::Vector3f(static_cast<float>(1 - u - v), static_cast<float>(u), static_cast<float>(v))};
    cand_pos[i] = position_of(candidates[i]);
    float m = 0;
    for (int j = 0; j < 3; ++j) m += candidates[i].bary[j] * motion[face.triangles(f, j)];
    weight[i] = std::pow(m + 3.0, options.density_exponent);
    dmin[i] = std::numeric_limits<double>::infinity();
  }
  auto update = [&](const Eigen::Vector3d& p) {
    for (int i = 0; i < options.candidate_points; ++i) dmin[i] = std::min(dmin[i], (cand_pos[i] - p).norm());
  };
  for (const auto& loc : locations) update(position_of(loc));
  std::vector<SurfaceLocation> chosen;
  for (int k = 0; k < options.face; ++k) {
    int best = 0;
    for (int i = 1; i < options.candidate_points; ++i)
      if (dmin[i] * weight[i] > dmin[best] * weight[best]) best = i;
    chosen.push_back(candidates[best]);
    update(cand_pos[best]);
  }
  // Label top to bottom, then left to right, so neighbouring numbers are neighbours on the face.
  std::sort(chosen.begin(), chosen.end(), [&](const SurfaceLocation& a, const SurfaceLocation& b) {
    const Eigen::Vector3d pa = position_of(a), pb = position_of(b);
    const double ra = std::round(pa.y() / 8.0), rb = std::round(pb.y() / 8.0);
    return ra != rb ? ra > rb : pa.x() < pb.x();
  });
  for (int k = 0; k < options.face; ++k) {
    std::snprintf(label, sizeof label, "FACE%03d", k + 1);
    add(label, MarkerRegion::Face, chosen[k]);
  }

  // --- Per-marker basis.
  const int N = layout.marker_count(), S = face.shape_count();
  layout.triangles.resize(N);
  layout.barycentrics.resize(N, 3);
  layout.neutral.resize(N, 3);
  layout.max_displacement.resize(N);
  layout.deltas.assign(S, RowMatrixX3f(N, 3));
  for (int i = 0; i < N; ++i) {
    layout.triangles[i] = locations[i].triangle;
    layout.barycentrics.row(i) = locations[i].bary.transpose();
    layout.neutral.row(i) = face.surface_point(face.neutral, locations[i].triangle, locations[i].bary).transpose();
    float m = 0;
    for (int k = 0; k < S; ++k) {
      layout.deltas[k].row(i) = face.surface_point(face.deltas[k], locations[i].triangle, locations[i].bary).transpose();
      m = std::max(m, layout.deltas[k].row(i).norm());
    }
    layout.max_displacement[i] = m;
  }
  return layout;
}

}  // namespace dh
