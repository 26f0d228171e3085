// Synthetic face fixture for the dense tests (see synthetic_face.h).
#include "dense/synthetic_face.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <stdexcept>

#include "common/dense_decompositions.h"
#include "synth/face_basis.h"

namespace dh::test {
namespace {

const char* kShapes[] = {"jawOpen",          "mouthClose",       "mouthFunnel",     "mouthPucker",
                         "mouthStretch_L",   "mouthStretch_R",   "mouthSmile_L",    "mouthSmile_R",
                         "mouthRollLower",   "mouthRollUpper",   "mouthShrugLower", "mouthShrugUpper",
                         "mouthPress_L",     "mouthPress_R",     "mouthLowerDown_L", "mouthLowerDown_R",
                         "mouthUpperUp_L",   "mouthUpperUp_R"};

// The iBUG-68 landmark vertices (tests/data/ict-face/landmark_vertices.txt: '#' comment lines, then one
// vertex index per line, from ICT's vertex_indices.json).
std::vector<int> read_landmarks(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::vector<int> landmarks;
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') landmarks.push_back(std::stoi(line));
  if (landmarks.size() != 68) throw std::runtime_error(path + ": expected 68 landmark vertices");
  return landmarks;
}

}  // namespace

RowMatrixX3f IctFace::deformed(const Eigen::VectorXf& w) const {
  RowMatrixX3f x = neutral;
  for (size_t k = 0; k < deltas.size(); ++k) x += w[static_cast<Eigen::Index>(k)] * deltas[k];
  return x;
}

const IctFace& ict_face() {
  static const IctFace face = [] {
    IctFace f;
    // The bundled face basis (assets/ict-face, made from ICT's OBJs: cm -> mm, quads split (a b c d) ->
    // (a b c), (a c d)); the shapes in this fixture's order.
    const FaceBasis basis =
        load_face_basis(std::string(DENSEHEAD_SOURCE_DIR) + "/assets/ict-face/ict_face_basis.bin");
    f.neutral = basis.neutral;
    f.triangles = basis.triangles;
    for (const char* name : kShapes) {
      const int k = basis.shape_index(name);
      if (k < 0) throw std::runtime_error(std::string("face basis: no shape ") + name);
      f.deltas.push_back(basis.deltas[static_cast<size_t>(k)]);
    }
    f.landmarks = read_landmarks(std::string(DENSEHEAD_TEST_DATA_DIR) + "/ict-face/landmark_vertices.txt");
    return f;
  }();
  return face;
}

Eigen::Vector3d true_location(const RowMatrixX3f& x, int t, const Eigen::Vector3f& b) {
  const IctFace& face = ict_face();
  Eigen::Vector3f p = Eigen::Vector3f::Zero();
  for (int k = 0; k < 3; ++k) p += b[k] * x.row(face.triangles(t, k)).transpose();
  return p.cast<double>();
}

double rotation_error_degrees(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a * b.transpose()).trace() - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

SyntheticSet make_synthetic_set(const SyntheticOptions& opt) {
  const IctFace& face = ict_face();
  std::mt19937 rng(opt.seed);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int V = static_cast<int>(face.neutral.rows()), S = static_cast<int>(face.deltas.size());
  SyntheticSet set;

  // Markers: greedy Poisson-disk over vertices that move (spacing 9 mm), denser (4 mm) near the mouth,
  // plus 5 rigid ones (vertices that move least, far apart).
  Eigen::VectorXf motion = Eigen::VectorXf::Zero(V);
  for (const auto& d : face.deltas) motion = motion.cwiseMax(d.rowwise().norm());
  Eigen::Vector3f mouth = Eigen::Vector3f::Zero();
  for (int l = 48; l < 68; ++l) mouth += face.neutral.row(face.landmarks[l]).transpose();
  mouth /= 20;
  std::vector<int> order(V);
  for (int i = 0; i < V; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<int> chosen;
  for (int v : order) {
    const Eigen::Vector3f p = face.neutral.row(v);
    // The front of the face (ICT looks along +z; eyes at y ≈ 34, chin at y ≈ −76 mm), like painted markers.
    if (std::abs(p.x()) > 60 || p.y() > 45 || p.y() < -85 || p.z() < 75) continue;
    if (motion[v] < 0.05f && std::abs(p.y() - 34) < 12) continue;  // not on the eyes
    const float near_mouth = (p - mouth).norm();
    const float spacing = near_mouth < 30 ? 4.5f : 8.0f;
    bool ok = true;
    for (int c : chosen)
      if ((face.neutral.row(c).transpose() - p).norm() < spacing) {
        ok = false;
        break;
      }
    if (ok) chosen.push_back(v);
  }
  set.marker_vertices = chosen;
  const int N = static_cast<int>(chosen.size());
  for (int i = 0; i < N; ++i) {
    const Eigen::Vector3f p = face.neutral.row(chosen[i]);
    if ((p - mouth).norm() < 30 && std::abs(p.x() - mouth.x()) < 22) {
      // upper / lower lip by the vertical offset from the mouth centre (lips only, not the chin)
      const float dy = p.y() - mouth.y();
      if (dy > 1.0f && dy < 12) set.upper_lip.push_back(i);
      if (dy < -1.0f && dy > -12) set.lower_lip.push_back(i);
    }
  }
  // Low-rank weights: w = W z, W ≥ 0 sparse-ish, z ∈ [0,1]^q.
  set.mixing = Eigen::MatrixXf::Zero(S, opt.q);
  for (int s = 0; s < S; ++s)
    for (int k = 0; k < opt.q; ++k)
      if (uni(rng) < 0.3f) set.mixing(s, k) = 0.1f + 0.3f * uni(rng);
  for (int k = 0; k < opt.q; ++k) set.mixing(k % S, k) = 0.6f;  // every latent does something
  set.mixing(0, 0) = 0.6f;  // jaw opening is the first, as in speech

  // Sparse model by PCA over frames of random z (complete data: this fixture tests §4, not §3).
  const int T = 400;
  Eigen::MatrixXd X(T, 3 * N);
  for (int t = 0; t < T; ++t) {
    Eigen::VectorXf z(opt.q);
    for (int k = 0; k < opt.q; ++k) z[k] = uni(rng);
    const Eigen::VectorXf w = set.mixing * z;
    for (int i = 0; i < N; ++i) {
      Eigen::Vector3f p = face.neutral.row(chosen[i]);
      for (int s = 0; s < S; ++s) p += w[s] * face.deltas[s].row(chosen[i]).transpose();
      X.block<1, 3>(t, 3 * i) = p.cast<double>().transpose();
    }
  }
  SparseModel& m = set.model;
  for (int i = 0; i < N; ++i) m.labels.push_back("M" + std::to_string(i));
  m.mean = X.colwise().mean().transpose();
  const Eigen::MatrixXd Xc = X.rowwise() - m.mean.transpose();
  // PCA through the T × T Gram matrix (T < 3N): eigenvectors u, modes = Xcᵀu / ‖Xcᵀu‖.
  const SymmetricEigen eig = symmetric_eigen(Xc * Xc.transpose());
  m.modes.resize(3 * N, opt.q);
  m.sigma.resize(opt.q);
  m.explained_variance.resize(opt.q);
  const double total = eig.values.sum();
  for (int k = 0; k < opt.q; ++k) {
    const int c = T - 1 - k;
    const Eigen::VectorXd mode = Xc.transpose() * eig.vectors.col(c);
    m.modes.col(k) = mode.normalized();
    m.sigma[k] = std::sqrt(std::max(0.0, eig.values[c]) / (T - 1.0));
    m.explained_variance[k] = eig.values[c] / total;
  }
  m.observation_rate = Eigen::VectorXd::Ones(N);

  // Vertex → incident triangles, for re-sampling.
  std::vector<std::vector<int>> incident(V);
  for (int f = 0; f < face.triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) incident[face.triangles(f, k)].push_back(f);

  for (int si = 0; si < opt.scans; ++si) {
    SyntheticScan sc;
    sc.latent = Eigen::VectorXd(opt.q);
    for (int k = 0; k < opt.q; ++k) sc.latent[k] = uni(rng);
    if (si == 0) sc.latent.setConstant(0.5);  // the reference: a mid-open mouth
    sc.weights = set.mixing * sc.latent.cast<float>();
    const RowMatrixX3f x = face.deformed(sc.weights);
    // Re-sample: each vertex slides to a random point of one of its triangles.
    RowMatrixX3f pos(V, 3);
    sc.source_triangle.resize(V);
    sc.source_bary.resize(V);
    for (int v = 0; v < V; ++v) {
      if (incident[v].empty()) {
        pos.row(v) = x.row(v);
        sc.source_triangle[v] = -1;
        continue;
      }
      const int f = incident[v][static_cast<size_t>(uni(rng) * incident[v].size()) % incident[v].size()];
      Eigen::Vector3f b = Eigen::Vector3f::Zero();
      const float a1 = 0.3f * uni(rng), a2 = 0.3f * uni(rng);
      for (int k = 0; k < 3; ++k) {
        const int vk = face.triangles(f, k);
        b[k] = vk == v ? 1 - a1 - a2 : 0;
      }
      int other = 0;
      for (int k = 0; k < 3; ++k)
        if (face.triangles(f, k) != v) b[k] = other++ == 0 ? a1 : a2;
      sc.source_triangle[v] = f;
      sc.source_bary[v] = b;
      pos.row(v) = true_location(x, f, b).cast<float>().transpose();
      for (int c = 0; c < 3; ++c) pos(v, c) += static_cast<float>(opt.noise_mm * gauss(rng));
    }
    // Holes: drop triangles near a few random vertices in the cheeks/forehead.
    std::vector<Eigen::Vector3f> hole_centres;
    for (int h = 0; h < opt.holes; ++h) hole_centres.push_back(pos.row(order[(7 * si + 13 * h) % V]).transpose());
    std::vector<Eigen::Vector3i> tris;
    for (int f = 0; f < face.triangles.rows(); ++f) {
      const Eigen::Vector3f c =
          (pos.row(face.triangles(f, 0)) + pos.row(face.triangles(f, 1)) + pos.row(face.triangles(f, 2))).transpose() / 3;
      bool drop = false;
      for (const auto& hc : hole_centres) drop |= (c - hc).norm() < 4.0f;
      if (!drop) tris.push_back(face.triangles.row(f).transpose());
    }
    // Random scanner pose: any rotation, translation up to ~400 mm.
    Eigen::Quaterniond qr(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    qr.normalize();
    sc.rotation = qr.toRotationMatrix();
    sc.translation = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)) * 200.0;
    sc.scale = opt.scale;
    sc.translation *= opt.scale;
    sc.mesh.positions.resize(V, 3);
    for (int v = 0; v < V; ++v)
      sc.mesh.positions.row(v) =
          (opt.scale * sc.rotation * pos.row(v).cast<double>().transpose() + sc.translation).cast<float>().transpose();
    sc.mesh.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (size_t f = 0; f < tris.size(); ++f) sc.mesh.triangles.row(f) = tris[f].transpose();
    set.scans.push_back(std::move(sc));
  }
  return set;
}

}  // namespace dh::test
