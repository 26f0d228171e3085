#include "synth/scan_synthesis.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "common/error.h"
#include "synth/face_geometry.h"
#include "synth/random.h"

namespace dh {

using namespace synth;

const std::vector<VisemeSpec>& sample_visemes() {
  // Blends of the ICT mouth shapes that look like each sound (French SAMPA labels).
  static const std::vector<VisemeSpec> visemes{
      {"a", "open /a/: jaw open", {{"jawOpen", 0.55f}, {"mouthLowerDown_L", 0.3f}, {"mouthLowerDown_R", 0.3f},
                                   {"mouthUpperUp_L", 0.12f}, {"mouthUpperUp_R", 0.12f}, {"mouthStretch_L", 0.1f},
                                   {"mouthStretch_R", 0.1f}}},
      {"e", "close-mid /e/: spread, half open", {{"jawOpen", 0.22f}, {"mouthSmile_L", 0.35f}, {"mouthSmile_R", 0.35f},
                                                 {"mouthStretch_L", 0.25f}, {"mouthStretch_R", 0.25f},
                                                 {"mouthLowerDown_L", 0.15f}, {"mouthLowerDown_R", 0.15f}}},
      {"E", "open-mid /ɛ/: spread, open", {{"jawOpen", 0.36f}, {"mouthSmile_L", 0.2f}, {"mouthSmile_R", 0.2f},
                                           {"mouthStretch_L", 0.2f}, {"mouthStretch_R", 0.2f},
                                           {"mouthLowerDown_L", 0.25f}, {"mouthLowerDown_R", 0.25f}}},
      {"i", "close /i/: spread (smile), nearly closed", {{"jawOpen", 0.08f}, {"mouthSmile_L", 0.6f},
                                                         {"mouthSmile_R", 0.6f}, {"mouthStretch_L", 0.45f},
                                                         {"mouthStretch_R", 0.45f}, {"mouthUpperUp_L", 0.1f},
                                                         {"mouthUpperUp_R", 0.1f}}},
      {"o", "close-mid rounded /o/: funnel, half open", {{"jawOpen", 0.25f}, {"mouthFunnel", 0.55f},
                                                         {"mouthPucker", 0.35f}}},
      {"O", "open-mid rounded /ɔ/: funnel, open", {{"jawOpen", 0.42f}, {"mouthFunnel", 0.55f}, {"mouthPucker", 0.1f},
                                                   {"mouthLowerDown_L", 0.15f}, {"mouthLowerDown_R", 0.15f}}},
      {"u", "close rounded /u/: pucker", {{"jawOpen", 0.08f}, {"mouthPucker", 0.85f}, {"mouthFunnel", 0.3f}}},
      {"y", "close front rounded /y/: pucker", {{"jawOpen", 0.1f}, {"mouthPucker", 0.7f}, {"mouthFunnel", 0.15f},
                                               {"mouthShrugUpper", 0.15f}}},
      {"2", "close-mid front rounded /ø/", {{"jawOpen", 0.18f}, {"mouthPucker", 0.55f}, {"mouthFunnel", 0.4f}}},
      {"9", "open-mid front rounded /œ/", {{"jawOpen", 0.32f}, {"mouthFunnel", 0.45f}, {"mouthPucker", 0.25f},
                                           {"mouthLowerDown_L", 0.1f}, {"mouthLowerDown_R", 0.1f}}},
      {"f", "/f/: lower lip up to the upper teeth", {{"jawOpen", 0.06f}, {"mouthRollLower", 0.6f},
                                                     {"mouthUpperUp_L", 0.3f}, {"mouthUpperUp_R", 0.3f},
                                                     {"mouthShrugLower", 0.2f}}},
      {"s", "/s/: teeth close, lips slightly open and spread", {{"jawOpen", 0.08f}, {"mouthSmile_L", 0.25f},
                                                                {"mouthSmile_R", 0.25f}, {"mouthStretch_L", 0.3f},
                                                                {"mouthStretch_R", 0.3f}, {"mouthUpperUp_L", 0.1f},
                                                                {"mouthUpperUp_R", 0.1f}, {"mouthLowerDown_L", 0.15f},
                                                                {"mouthLowerDown_R", 0.15f}}},
      {"S", "/ʃ/: slightly open, rounded and protruded", {{"jawOpen", 0.1f}, {"mouthFunnel", 0.6f},
                                                          {"mouthPucker", 0.3f}, {"mouthUpperUp_L", 0.2f},
                                                          {"mouthUpperUp_R", 0.2f}, {"mouthLowerDown_L", 0.2f},
                                                          {"mouthLowerDown_R", 0.2f}}},
      {"m", "/m/: lips closed and pressed", {{"jawOpen", 0.08f}, {"mouthClose", 0.08f}, {"mouthPress_L", 0.5f},
                                             {"mouthPress_R", 0.5f}, {"mouthRollLower", 0.1f},
                                             {"mouthRollUpper", 0.1f}}},
      {"neutral", "rest: all weights 0", {}},
  };
  return visemes;
}

std::vector<float> viseme_weights(const VisemeSpec& spec, const FaceBasis& face) {
  std::vector<float> w(face.shape_count(), 0.0f);
  for (const auto& [name, value] : spec.shape_weights) {
    const int k = face.shape_index(name);
    if (k < 0) throw Error("viseme " + spec.label + ": the face has no shape '" + name + "'");
    w[k] = value;
  }
  return w;
}

namespace {

// A working triangle: its ICT parent and the barycentrics of its three corners in that parent.
struct WorkTriangle {
  int v[3];
  int parent;
  Eigen::Matrix3f corner_bary;  // row j = corner j's barycentrics in the parent
};

Eigen::Matrix3d random_rotation(Rng& rng) {
  // Uniform on SO(3): a normalised Gaussian quaternion.
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  q.normalize();
  return q.toRotationMatrix();
}

// Closes the mouth opening where the lips touch: a zipper of triangles between the opening's upper and lower
// paths (both from one inner corner to the other), each triangle added only where its two edges across the
// gap are at most `gap_mm` long on the deformed face `positions`. Oriented like the mesh: a new triangle
// holds each boundary edge it closes in the opposite direction. Returns the triangles (vertex triples).
std::vector<std::array<int, 3>> weld_touching_lips(const RowMatrixX3f& positions, const RowMatrixX3i& triangles,
                                                   const Eigen::Vector3f& left_corner,
                                                   const Eigen::Vector3f& right_corner, double gap_mm) {
  const auto loops = boundary_loops(triangles, static_cast<int>(positions.rows()));
  const MouthOpening mouth = find_mouth_opening(positions, loops, left_corner, right_corner);
  std::vector<std::array<int, 3>> added;
  if (!mouth.loop) return added;
  // a: the upper path in loop order (edges a_i -> a_i+1); c: the lower path reversed, so it starts at a's
  // first corner too (edges c_j+1 -> c_j).
  std::vector<int> a, c;
  for (int i : mouth.upper) a.push_back(mouth.loop->vertices[i]);
  for (int i : mouth.lower) c.push_back(mouth.loop->vertices[i]);
  std::reverse(c.begin(), c.end());
  auto dist = [&](int u, int v) { return (positions.row(u) - positions.row(v)).norm(); };
  size_t i = 0, j = 0;
  while (i + 1 < a.size() || j + 1 < c.size()) {
    const bool advance_a = j + 1 >= c.size() || (i + 1 < a.size() && dist(a[i + 1], c[j]) <= dist(a[i], c[j + 1]));
    const std::array<int, 3> t = advance_a ? std::array<int, 3>{a[i + 1], a[i], c[j]}
                                           : std::array<int, 3>{c[j], c[j + 1], a[i]};
    const int across = advance_a ? c[j] : a[i];  // the corner on the other lip
    const int u = advance_a ? a[i] : c[j], w = advance_a ? a[i + 1] : c[j + 1];
    const bool degenerate = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    if (!degenerate && dist(u, across) <= gap_mm && dist(w, across) <= gap_mm) added.push_back(t);
    advance_a ? ++i : ++j;
  }
  return added;
}

// The re-tessellated working mesh: every vertex a surface location on the ICT face (parent triangle +
// barycentrics), every triangle its parent and its corners' barycentrics in it.
struct WorkMesh {
  std::vector<int> loc_tri;
  std::vector<Eigen::Vector3f> loc_bary;
  std::vector<WorkTriangle> tris;

  int vertex_count() const { return static_cast<int>(loc_tri.size()); }
  int triangle_count() const { return static_cast<int>(tris.size()); }
  RowMatrixX3i triangles() const {
    RowMatrixX3i t(triangle_count(), 3);
    for (int f = 0; f < triangle_count(); ++f) t.row(f) << tris[f].v[0], tris[f].v[1], tris[f].v[2];
    return t;
  }
};

// The ICT face itself as a working mesh: each vertex at a corner of the first triangle that uses it.
WorkMesh ict_work_mesh(const FaceBasis& face) {
  const int V0 = face.vertex_count(), F0 = face.triangle_count();
  WorkMesh mesh;
  mesh.loc_tri.resize(V0);
  mesh.loc_bary.resize(V0);
  std::vector<char> seen(V0, 0);
  for (int f = 0; f < F0; ++f)
    for (int j = 0; j < 3; ++j) {
      const int v = face.triangles(f, j);
      if (seen[v]) continue;
      seen[v] = 1;
      mesh.loc_tri[v] = f;
      mesh.loc_bary[v] = Eigen::Vector3f::Unit(j);
    }
  mesh.tris.resize(F0);
  for (int f = 0; f < F0; ++f)
    mesh.tris[f] = {
        {face.triangles(f, 0), face.triangles(f, 1), face.triangles(f, 2)}, f, Eigen::Matrix3f::Identity()};
  return mesh;
}

// (1) Splits a random subset of the ICT triangles 1 -> 3 at interior points away from the edges. Returns
// how many.
int split_triangles(WorkMesh& mesh, const ScanOptions& options, Rng& rng) {
  const int F0 = mesh.triangle_count();
  std::vector<int> order(F0);
  std::iota(order.begin(), order.end(), 0);
  for (int i = F0 - 1; i > 0; --i) std::swap(order[i], order[rng.below(i + 1)]);
  const int splits =
      std::min(F0, options.min_splits + rng.below(options.max_splits - options.min_splits + 1));
  for (int s = 0; s < splits; ++s) {
    const int f = order[s];
    Eigen::Vector3f b;
    do {
      b = Eigen::Vector3f(static_cast<float>(rng.uniform()), static_cast<float>(rng.uniform()),
                          static_cast<float>(rng.uniform()));
      b /= b.sum();
    } while (b.minCoeff() < 0.15f);
    const int p = mesh.vertex_count();
    mesh.loc_tri.push_back(f);
    mesh.loc_bary.push_back(b);
    const WorkTriangle t = mesh.tris[f];
    // (a b c) -> (a b p), (b c p), (c a p)
    for (int e = 0; e < 3; ++e) {
      WorkTriangle n;
      n.v[0] = t.v[e];
      n.v[1] = t.v[(e + 1) % 3];
      n.v[2] = p;
      n.parent = f;
      n.corner_bary.row(0) = t.corner_bary.row(e);
      n.corner_bary.row(1) = t.corner_bary.row((e + 1) % 3);
      n.corner_bary.row(2) = b.transpose();
      if (e == 0)
        mesh.tris[f] = n;
      else
        mesh.tris.push_back(n);
    }
  }
  return splits;
}

// (2) Every vertex moved within its one-ring: its new surface location (ICT triangle + barycentrics) and
// its position on the neutral face.
class Relocation {
 public:
  Relocation(const FaceBasis& face, const WorkMesh& mesh, const ScanOptions& options, Rng& rng)
      : face_(face),
        mesh_(mesh),
        options_(options),
        rng_(rng),
        V_(mesh.vertex_count()),
        ring_(V_),
        move_tri_(V_),
        move_target_(V_),
        move_amount_(V_),
        new_tri(V_),
        new_bary(V_),
        neutral_pos(V_, 3) {
    for (int f = 0; f < mesh.triangle_count(); ++f)
      for (int j = 0; j < 3; ++j) ring_[mesh.tris[f].v[j]].push_back({f, j});
  }

  // Draws and applies every vertex's move; a move that folds a triangle is drawn again, a little shorter
  // each pass, but never shorter than half the minimum: a vertex never stays on its ICT vertex. Returns the
  // triangles still folded.
  int run() {
    for (int v = 0; v < V_; ++v) draw_move(v, 1.0);
    for (int v = 0; v < V_; ++v) relocate(v);
    const RowMatrixX3f parent_normals = triangle_normals(face_.neutral, face_.triangles);
    int folded = 0;
    for (int pass = 0; pass < 12; ++pass) {
      std::vector<char> redraw(V_, 0);
      folded = 0;
      for (const WorkTriangle& t : mesh_.tris) {
        const Eigen::Vector3f a = neutral_pos.row(t.v[0]), b = neutral_pos.row(t.v[1]),
                              c = neutral_pos.row(t.v[2]);
        const Eigen::Vector3f n = (b - a).cross(c - a);
        const float len = n.norm();
        // Parent normal as the reference; a triangle turned by more than ~60° or collapsed counts as folded.
        if (len < 1e-4f || n.dot(parent_normals.row(t.parent).transpose()) < 0.5f * len) {
          ++folded;
          for (int k = 0; k < 3; ++k) redraw[t.v[k]] = 1;
        }
      }
      if (folded == 0) break;
      for (int v = 0; v < V_; ++v)
        if (redraw[v]) {
          draw_move(v, std::max(0.5, std::pow(0.85, pass + 1)));
          relocate(v);
        }
    }
    return folded;
  }

 private:
  const FaceBasis& face_;
  const WorkMesh& mesh_;
  const ScanOptions& options_;
  Rng& rng_;
  const int V_;
  std::vector<std::vector<std::pair<int, int>>> ring_;  // vertex -> (triangle, corner)
  std::vector<int> move_tri_;
  std::vector<Eigen::Vector3f> move_target_;  // barycentrics in the working triangle move_tri_
  std::vector<float> move_amount_;

 public:
  std::vector<int> new_tri;
  std::vector<Eigen::Vector3f> new_bary;
  RowMatrixX3f neutral_pos;

 private:
  void draw_move(int v, double scale) {
    const auto [f, j] = ring_[v][rng_.below(static_cast<int>(ring_[v].size()))];
    Eigen::Vector3f lambda;
    do {
      lambda = Eigen::Vector3f(static_cast<float>(rng_.uniform()), static_cast<float>(rng_.uniform()),
                               static_cast<float>(rng_.uniform()));
      lambda /= lambda.sum();
    } while (lambda[j] > 0.5f);  // a point well away from the vertex itself
    move_tri_[v] = f;
    move_target_[v] = lambda;
    move_amount_[v] = static_cast<float>(scale * rng_.uniform(options_.relocate_min, options_.relocate_max));
  }
  void relocate(int v) {
    const WorkTriangle& t = mesh_.tris[move_tri_[v]];
    int j = 0;
    while (t.v[j] != v) ++j;
    const Eigen::Vector3f in_work =
        (1 - move_amount_[v]) * Eigen::Vector3f::Unit(j) + move_amount_[v] * move_target_[v];
    new_tri[v] = t.parent;
    new_bary[v] = (in_work.transpose() * t.corner_bary).transpose();
    neutral_pos.row(v) = face_.surface_point(face_.neutral, new_tri[v], new_bary[v]).transpose();
  }
};

// (3) Holes: small disks, away from the lips, on the front of the face. Marks the removed triangles;
// returns how many holes.
int cut_holes(const WorkMesh& mesh, const RowMatrixX3f& neutral_pos, const MarkerLayout& layout,
              const ScanOptions& options, Rng& rng, std::vector<char>& removed) {
  const int V = mesh.vertex_count(), F = mesh.triangle_count();
  const RowMatrixX3f work_normals = vertex_normals(neutral_pos, mesh.triangles());
  const int holes = options.min_holes + rng.below(options.max_holes - options.min_holes + 1);
  const std::vector<int> lips = layout.lip_markers();
  for (int h = 0, tries = 0; h < holes && tries < 10000; ++tries) {
    const int v = rng.below(V);
    const Eigen::Vector3f c = neutral_pos.row(v);
    if (work_normals(v, 2) < 0.5f) continue;
    double lip_distance = 1e30;
    for (int m : lips) lip_distance = std::min<double>(lip_distance, (layout.neutral.row(m) - c.transpose()).norm());
    if (lip_distance < options.hole_lip_clearance_mm) continue;
    const double r = rng.uniform(options.hole_min_radius_mm, options.hole_max_radius_mm);
    for (int f = 0; f < F; ++f) {
      const Eigen::Vector3f centroid =
          (neutral_pos.row(mesh.tris[f].v[0]) + neutral_pos.row(mesh.tris[f].v[1]) +
           neutral_pos.row(mesh.tris[f].v[2])) /
          3.0f;
      if ((centroid.transpose() - c.transpose()).norm() < r) removed[f] = 1;
    }
    ++h;
  }
  return holes;
}

// (3b) Touching lips welded into one surface: appends the bridging triangles (no ICT parent) to the
// working mesh and returns how many.
int weld_lips(const FaceBasis& face, const RowMatrixX3f& deformed, const Relocation& located, double weld_mm,
              WorkMesh& mesh, std::vector<char>& removed) {
  const int V = mesh.vertex_count(), F = mesh.triangle_count();
  RowMatrixX3f work_deformed(V, 3);
  for (int v = 0; v < V; ++v)
    work_deformed.row(v) = face.surface_point(deformed, located.new_tri[v], located.new_bary[v]).transpose();
  RowMatrixX3i kept(F, 3);
  Eigen::Index k = 0;
  for (int f = 0; f < F; ++f)
    if (!removed[f]) kept.row(k++) << mesh.tris[f].v[0], mesh.tris[f].v[1], mesh.tris[f].v[2];
  kept.conservativeResize(k, 3);
  const LipLandmarks& landmarks = ict_lip_landmarks();
  int welded = 0;
  for (const auto& t :
       weld_touching_lips(work_deformed, kept, deformed.row(landmarks.inner_corner_left).transpose(),
                          deformed.row(landmarks.inner_corner_right).transpose(), weld_mm)) {
    mesh.tris.push_back({{t[0], t[1], t[2]}, -1, Eigen::Matrix3f::Zero()});
    removed.push_back(0);
    ++welded;
  }
  return welded;
}

// (4) The kept triangles and the vertices they use, both in shuffled order, and each vertex's new index.
struct Compaction {
  std::vector<int> triangles, vertices, new_index;
};

Compaction compact_and_shuffle(const WorkMesh& mesh, const std::vector<char>& removed, Rng& rng) {
  const int V = mesh.vertex_count();
  Compaction out;
  std::vector<char> used(V, 0);
  for (int f = 0; f < mesh.triangle_count(); ++f)
    if (!removed[f]) {
      out.triangles.push_back(f);
      for (int k = 0; k < 3; ++k) used[mesh.tris[f].v[k]] = 1;
    }
  for (int v = 0; v < V; ++v)
    if (used[v]) out.vertices.push_back(v);
  const int n = static_cast<int>(out.vertices.size());
  for (int i = n - 1; i > 0; --i) std::swap(out.vertices[i], out.vertices[rng.below(i + 1)]);
  for (int i = static_cast<int>(out.triangles.size()) - 1; i > 0; --i)
    std::swap(out.triangles[i], out.triangles[rng.below(i + 1)]);
  out.new_index.assign(V, -1);
  for (int i = 0; i < n; ++i) out.new_index[out.vertices[i]] = i;
  return out;
}

// (5) Positions on the deformed face, noise, the scanner transform; normals and UVs.
void place_in_scanner(const FaceBasis& face, const RowMatrixX3f& deformed, const WorkMesh& work,
                      const Relocation& located, const Compaction& kept, const ScanOptions& options,
                      const Eigen::Vector4f& uv_transform, Rng& rng, SynthScan& scan) {
  scan.rotation = random_rotation(rng);
  Eigen::Vector3d t;
  do {
    t = Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  } while (t.norm() > 1.0);
  scan.translation = t * options.max_translation_mm;
  scan.units_per_mm = options.units_per_mm;
  const int n = static_cast<int>(kept.vertices.size());
  scan.location_triangles.resize(n);
  scan.location_barycentrics.resize(n, 3);
  scan.true_positions.resize(n, 3);
  Mesh& mesh = scan.mesh;
  mesh.positions.resize(n, 3);
  mesh.uvs.resize(n, 2);
  for (int i = 0; i < n; ++i) {
    const int v = kept.vertices[i];
    const int tri = located.new_tri[v];
    const Eigen::Vector3f& bary = located.new_bary[v];
    scan.location_triangles[i] = tri;
    scan.location_barycentrics.row(i) = bary.transpose();
    const Eigen::Vector3f p = face.surface_point(deformed, tri, bary);
    scan.true_positions.row(i) = p.transpose();
    const Eigen::Vector3d noisy =
        p.cast<double>() + options.noise_mm * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    mesh.positions.row(i) = (options.units_per_mm * (scan.rotation * noisy + scan.translation)).cast<float>().transpose();
    const Eigen::Vector2f uv = face.surface_uv(tri, bary);
    mesh.uvs.row(i) << uv.x() * uv_transform[0] + uv_transform[2], uv.y() * uv_transform[1] + uv_transform[3];
  }
  mesh.triangles.resize(static_cast<Eigen::Index>(kept.triangles.size()), 3);
  for (std::size_t i = 0; i < kept.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k)
      mesh.triangles(static_cast<Eigen::Index>(i), k) = kept.new_index[work.tris[kept.triangles[i]].v[k]];
  mesh.normals = vertex_normals(mesh.positions, mesh.triangles);
}

}  // namespace

// The steps (1)-(5) of scan_synthesis.h, drawing from one random stream in this order.
SynthScan synthesize_scan(const FaceBasis& face, const MarkerLayout& layout, const VisemeSpec& viseme,
                          const ScanOptions& options, const Eigen::Vector4f& uv_transform) {
  Rng rng(options.seed, "scan:" + viseme.label);
  SynthScan scan;
  scan.label = viseme.label;
  scan.weights = viseme_weights(viseme, face);
  WorkMesh work = ict_work_mesh(face);
  scan.splits = split_triangles(work, options, rng);
  Relocation located(face, work, options, rng);
  scan.folded = located.run();
  std::vector<char> removed(work.triangle_count(), 0);
  scan.holes = cut_holes(work, located.neutral_pos, layout, options, rng, removed);
  const RowMatrixX3f deformed = face.deformed(scan.weights);
  if (options.weld_lips_mm > 0)
    scan.welded = weld_lips(face, deformed, located, options.weld_lips_mm, work, removed);
  const Compaction kept = compact_and_shuffle(work, removed, rng);
  place_in_scanner(face, deformed, work, located, kept, options, uv_transform, rng, scan);
  return scan;
}

}  // namespace dh
