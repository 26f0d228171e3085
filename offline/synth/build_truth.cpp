#include "synth/build_truth.h"

#include <Eigen/Geometry>
#include <cmath>
#include <map>

#include "common/dense_decompositions.h"
#include "common/error.h"
#include "common/format.h"

namespace dh {

namespace {

// The truth's head frame → the build's: x_build = R x_truth + t, from the rigid markers (fixed in the
// truth's head frame, their reference configuration in the build's), or from every marker's mean place.
struct FrameMap {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double rms_mm = 0;
  Eigen::Vector3d operator()(const Eigen::Vector3d& x) const { return R * x + t; }
  Eigen::Vector3d inverse(const Eigen::Vector3d& y) const { return R.transpose() * (y - t); }
};

FrameMap truth_to_build_frame(const SparseModel& model, const SampleTruth& truth) {
  std::map<std::string, int> index;
  for (int i = 0; i < truth.marker_count(); ++i) index[truth.labels[static_cast<size_t>(i)]] = i;
  auto truth_marker = [&](const std::string& label) {
    const auto it = index.find(label);
    if (it == index.end())
      throw Error(format("truth: marker %s of the build is not among the truth's markers: not this dataset's truth", label.c_str()));
    return it->second;
  };
  const bool rigid = model.rigid_markers.size() >= 3;
  const int n = rigid ? static_cast<int>(model.rigid_markers.size()) : model.marker_count();
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (int k = 0; k < n; ++k) {
    const int m = rigid ? model.rigid_markers[static_cast<size_t>(k)] : k;
    const int in = truth_marker(model.labels[static_cast<size_t>(m)]);
    // Rigid markers stand still in the head frame (any frame will do); the others: their mean place.
    const Eigen::MatrixXf block = truth.positions_head.middleCols(3 * in, 3);
    src.col(k) = rigid ? Eigen::Vector3d(block.row(0).cast<double>().transpose())
                       : Eigen::Vector3d(block.colwise().mean().cast<double>().transpose());
    dst.col(k) = rigid ? Eigen::Vector3d(model.rigid_reference.row(k).transpose())
                       : Eigen::Vector3d(model.mean.segment<3>(3 * m));
  }
  const Eigen::Matrix4d G = rigid_procrustes(src, dst);
  FrameMap f;
  f.R = G.topLeftCorner<3, 3>();
  f.t = G.topRightCorner<3, 1>();
  double sum = 0;
  for (int k = 0; k < n; ++k) sum += (f(src.col(k)) - dst.col(k)).squaredNorm();
  f.rms_mm = std::sqrt(sum / n);
  return f;
}

const ScanTruth& scan_truth(const SampleTruth& truth, const std::string& label) {
  const ScanTruth* s = truth.scan(label);
  if (!s) throw Error(format("truth: no scan %s in %s: not this dataset's truth", label.c_str(), truth.dir.string().c_str()));
  return *s;
}

// A scan's vertices in the truth's head frame: x = R⁻¹ (scan / units − t).
RowMatrixX3f scan_in_truth_frame(const LabelledScan& scan, const ScanTruth& st) {
  if (scan.mesh.vertex_count() != st.vertex_count())
    throw Error(format("%s: %d vertices, the truth's scan %s has %d: not this dataset's scan", scan.file.string().c_str(),
                       scan.mesh.vertex_count(), st.label.c_str(), st.vertex_count()));
  RowMatrixX3f out(scan.mesh.vertex_count(), 3);
  for (Eigen::Index v = 0; v < out.rows(); ++v) {
    const Eigen::Vector3d x = scan.mesh.positions.row(v).cast<double>().transpose();
    out.row(v) = (st.rotation.transpose() * (x / st.units_per_mm - st.translation)).cast<float>().transpose();
  }
  return out;
}

// How far a scan's vertices lie from their noise-free places: the scanner's noise when the truth is this
// scan's, far more when it is another dataset's (another seed gives other vertices).
void check_scan_matches(const LabelledScan& scan, const RowMatrixX3f& noisy, const ScanTruth& st, double noise_mm) {
  const double rms = std::sqrt((noisy - st.true_positions).rowwise().squaredNorm().mean());
  const double limit = std::max(1.0, 5 * std::sqrt(3.0) * noise_mm);
  if (!(rms <= limit))
    throw Error(format("%s: its vertices lie %.2f mm RMS from the truth's scan %s (the scanner's noise is %.2f mm per "
                       "axis): not this dataset's scan", scan.file.string().c_str(), rms, st.label.c_str(), noise_mm));
}

}  // namespace

void check_scans_match_truth(const std::vector<LabelledScan>& scans, const SampleTruth& truth) {
  for (const LabelledScan& scan : scans) {
    const ScanTruth& st = scan_truth(truth, scan.label);
    check_scan_matches(scan, scan_in_truth_frame(scan, st), st, truth.scan_noise_mm);
  }
}

BuildTruth build_truth(const BuildResult& build, const std::vector<LabelledScan>& scans, const SampleTruth& truth) {
  if (scans.size() != build.visemes.size())
    throw Error(format("truth: %zu scans for a build of %zu visemes", scans.size(), build.visemes.size()));
  const FrameMap frame = truth_to_build_frame(build.sparse.model, truth);
  if (frame.rms_mm > 5.0)
    throw Error(format("truth: the build's markers and the truth's do not agree (%.1f mm RMS after the best rigid fit): "
                       "not this dataset's truth", frame.rms_mm));
  const ScanTruth& reference = scan_truth(truth, build.visemes[static_cast<size_t>(build.reference)].label);
  const Eigen::Index V = build.reference_head.rows();
  if (reference.vertex_count() != V)
    throw Error(format("truth: the reference scan %s has %d vertices there, %td in the build: not this dataset's truth", reference.label.c_str(),
                       reference.vertex_count(), V));
  BuildTruth out;
  out.frame_fit_rms_mm = frame.rms_mm;
  for (size_t j = 0; j < build.visemes.size(); ++j) {
    const ScanTruth& st = scan_truth(truth, build.visemes[j].label);
    const RowMatrixX3f noisy = scan_in_truth_frame(scans[j], st);
    check_scan_matches(scans[j], noisy, st, truth.scan_noise_mm);
    const RowMatrixX3f face = truth.dense_shape(st.weights);
    VisemeTruth vt;
    vt.label = st.label;
    Eigen::MatrixX3d places_truth_frame(V, 3);
    for (Eigen::Index v = 0; v < V; ++v)
      places_truth_frame.row(v) = truth.face
                                      .surface_point(face, reference.location_triangles[static_cast<size_t>(v)],
                                                     reference.location_barycentrics.row(v).transpose())
                                      .cast<double>()
                                      .transpose();
    Eigen::MatrixX3d on_scan = static_cast<int>(j) == build.reference
                                   ? Eigen::MatrixX3d(build.reference_head.cast<double>())
                                   : points_on_scan(places_truth_frame, st.true_positions, scans[j].mesh.triangles,
                                                    noisy, 0.5, &out.off_the_scans);
    vt.places.resize(V, 3);
    for (Eigen::Index v = 0; v < V; ++v) {
      vt.places.row(v) = frame(places_truth_frame.row(v).transpose()).transpose();
      if (static_cast<int>(j) != build.reference) on_scan.row(v) = frame(on_scan.row(v).transpose()).transpose();
    }
    vt.scan_points = std::move(on_scan);
    out.visemes.push_back(std::move(vt));
  }
  return out;
}

}  // namespace dh
