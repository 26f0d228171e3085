// Test fixture shared by the dense sample tests: a synthesized sample (offline/synth) and the whole build
// on it, with the map from the truth's head frame (ICT × 10) into the model's head frame, and the true
// location of a model vertex (a reference scan vertex) on any deformed face.
#pragma once

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <string>

#include "common/dense_decompositions.h"
#include "dense/build_model.h"
#include "dense/truth_comparison.h"
#include "synth/sample_dataset.h"

namespace dh::test {

inline SynthOptions sample_synth_options(const std::string& capture, bool scans, int frames) {
  SynthOptions o;
  o.assets_dir = default_assets_dir(std::filesystem::path(DENSEHEAD_SOURCE_DIR) / "assets");
  o.capture = capture;
  o.frames = frames;
  o.scans = scans;
  o.texture_size = 512;  // the painted dots (1.3 mm) a few texels across: the build finds them (marker_dots.h)
  o.threads = 2;
  return o;
}

struct BuiltSample {
  SampleDataset data;
  BuildResult build;
  // Head frame of the truth → model frame: x_model = G_R x_head + G_t.
  Eigen::Matrix3d G_R;
  Eigen::Vector3d G_t;
};

inline BuiltSample build_sample(const SynthOptions& synth, const BuildOptions& options = {}) {
  BuiltSample r;
  try {
    r.data = synthesize_sample(synth);
  } catch (const std::exception& e) {
    std::printf("synthesize_sample failed: %s\n", e.what());
    throw;
  }
  std::vector<LabelledScan> scans;
  for (const auto& sc : r.data.scans) {
    scans.push_back({sc.label, sc.label + ".ply", sc.mesh});
    scans.back().mesh.texture = r.data.texture.image;  // as write_sample pairs each scan with its PNG
  }
  r.build = build_dense_model(r.data.markers, scans, options);
  // The model's head frame is the rigid reference (Procrustes of the rigid markers); find it in the truth's
  // head frame from the rigid markers' true positions (fixed in the head frame).
  const SparseModel& m = r.build.sparse.model;
  Eigen::Matrix3Xd src(3, m.rigid_markers.size()), dst(3, m.rigid_markers.size());
  for (size_t k = 0; k < m.rigid_markers.size(); ++k) {
    const int in = r.build.sparse.kept_markers[m.rigid_markers[k]];
    src.col(k) = r.data.markers_head.block<1, 3>(0, 3 * in).cast<double>().transpose();
    dst.col(k) = m.rigid_reference.row(k).transpose();
  }
  const Eigen::Matrix4d G = rigid_procrustes(src, dst);
  r.G_R = G.topLeftCorner<3, 3>();
  r.G_t = G.topRightCorner<3, 1>();
  return r;
}

inline Eigen::Vector3d surface_location(const FaceBasis& face, const RowMatrixX3f& x, int tri, const Eigen::Vector3f& b) {
  return face.surface_point(x, tri, b).cast<double>();
}

// True location of model vertex v (a reference scan vertex) on the deformed face x (of `face`, the sample's
// or another capture's of the same face), in the model frame.
inline Eigen::Vector3d model_frame_location(const BuiltSample& s, const FaceBasis& face, const RowMatrixX3f& x, int v) {
  const auto& rscan = s.data.scans[s.build.reference];
  return s.G_R * surface_location(face, x, rscan.location_triangles[v], rscan.location_barycentrics.row(v).transpose()) +
         s.G_t;
}

// Where a perfect transfer would have matched each model vertex in every viseme (d matrices, V × 3, model
// frame): its true place (`truth`, true_viseme_locations) on that viseme's scan as it is
// (truth_comparison.h: points_on_scan); the reference's own vertices for the reference (the transfer leaves
// them as they are). `missing`, if given, counts the places where a scan has no skin (the true place stands
// in there).
inline std::vector<Eigen::MatrixX3d> perfect_transfer_points(const BuiltSample& s,
                                                             const std::vector<Eigen::MatrixX3d>& truth,
                                                             long* missing = nullptr) {
  std::vector<Eigen::MatrixX3d> out;
  if (missing) *missing = 0;
  for (size_t j = 0; j < s.data.scans.size(); ++j) {
    if (static_cast<int>(j) == s.build.reference) {
      out.push_back(s.build.reference_head.cast<double>());
      continue;
    }
    const SynthScan& scan = s.data.scans[j];
    // The true places and the scan's vertices in the truth's head frame: x = R^T (scan / units − t).
    const Eigen::MatrixX3d places = ((truth[j].rowwise() - s.G_t.transpose()) * s.G_R);
    RowMatrixX3f noisy(scan.mesh.positions.rows(), 3);
    for (Eigen::Index v = 0; v < noisy.rows(); ++v)
      noisy.row(v) = (scan.rotation.transpose() *
                      (scan.mesh.positions.row(v).cast<double>().transpose() / scan.units_per_mm - scan.translation))
                         .cast<float>()
                         .transpose();
    long off = 0;
    const Eigen::MatrixX3d on_scan = points_on_scan(places, scan.true_positions, scan.mesh.triangles, noisy, 0.5, &off);
    if (missing) *missing += off;
    out.push_back((on_scan * s.G_R.transpose()).rowwise() + s.G_t.transpose());
  }
  return out;
}

}  // namespace dh::test
