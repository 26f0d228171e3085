// Test fixture of the dense tests that do not need the sample dataset: the ICT face (neutral + 18 mouth
// shapes, from the bundled face basis assets/ict-face/ict_face_basis.bin) as a linear face model, a marker
// subset of its vertices with a rank-q sparse model made from random low-rank weights, and "scans": visemes
// of that model, re-sampled (every vertex slid to a random point of an incident triangle, so scans do not
// correspond), holed, noised and moved into random scanner coordinates. Truth: the rigid transform, the
// weights, and each scan vertex's surface location (ICT triangle + barycentrics).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/sparse_model.h"

namespace dh::test {

struct IctFace {
  RowMatrixX3f neutral;  // V × 3 mm
  RowMatrixX3i triangles;
  std::vector<RowMatrixX3f> deltas;  // S × (V × 3) mm
  std::vector<int> landmarks;        // iBUG-68 vertex indices
  RowMatrixX3f deformed(const Eigen::VectorXf& w) const;
};
const IctFace& ict_face();  // loaded once

struct SyntheticScan {
  Mesh mesh;                       // scanner coordinates
  Eigen::Matrix3d rotation;        // head → scanner: y = s R x + t
  Eigen::Vector3d translation;
  double scale = 1;
  Eigen::VectorXf weights;         // ICT shape weights
  Eigen::VectorXd latent;          // z: weights = W z
  std::vector<int> source_triangle;       // per scan vertex, ICT triangle
  std::vector<Eigen::Vector3f> source_bary;  // and barycentrics
};

struct SyntheticSet {
  SparseModel model;                // q modes, head frame = ICT × 10 mm
  std::vector<int> marker_vertices; // N ICT vertices
  Eigen::MatrixXf mixing;           // S × q: weights = mixing · z
  std::vector<SyntheticScan> scans; // d
  std::vector<int> upper_lip, lower_lip;  // marker indices on the lips (for the mouth test)
};

struct SyntheticOptions {
  int q = 5;
  int scans = 12;
  double noise_mm = 0.05;
  int holes = 2;
  double scale = 1.0;   // scanner units per mm (0.1 = cm)
  unsigned seed = 1;
};
SyntheticSet make_synthetic_set(const SyntheticOptions& options = {});

// Truth of a scan-vertex-like surface location in another viseme (head frame).
Eigen::Vector3d true_location(const RowMatrixX3f& deformed, int triangle, const Eigen::Vector3f& bary);

double rotation_error_degrees(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace dh::test
