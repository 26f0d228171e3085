// ctest: one-process
// A capture that is already stabilised (in the head frame) and issue 13's hard set-up: 5 rigid markers on the
// forehead only. The sparse stage with head-motion compensation off (SparseModesOptions::
// compensate_head_motion = false, `--rigid-markers none`) against the same stage with it on, both against
// the oracle (PCA with the same q on the noise-free truth): the variance of the true marker motion that each
// model's modes leave unexplained.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <vector>

#include "common/dense_decompositions.h"
#include "sparse/oracle_pca.h"
#include "sparse/sparse_modes.h"
#include "track/marker_track.h"
#include "synth/face_basis.h"
#include "synth/sample_dataset.h"

using namespace dh;

namespace {

constexpr int kModes = 7;

// The capture as a stabilised one: every observed position taken back into the head frame (the noise stays).
MarkerSequence stabilised(const SampleDataset& ds) {
  MarkerSequence out = ds.markers;
  for (int t = 0; t < out.frame_count(); ++t)
    for (int i = 0; i < out.marker_count(); ++i) {
      if (!out.is_observed(t, i)) continue;
      const Eigen::Vector3d p = out.position(t, i).cast<double>();
      out.positions.block<1, 3>(t, 3 * i) =
          (ds.head.rotation[t].transpose() * (p - ds.head.translation[t])).transpose().cast<float>();
    }
  return out;
}

}  // namespace

TEST_CASE("stabilised capture, 5 forehead markers: the sparse stage with head-motion compensation off") {
  SynthOptions so;
  so.assets_dir = default_assets_dir(DENSEHEAD_SOURCE_DIR "/assets");
  so.scans = false;
  so.layout.head = 5;
  so.layout.head_placement = HeadPlacement::Forehead;
  const SampleDataset ds = synthesize_sample(so);
  const MarkerSequence capture = stabilised(ds);

  SparseModesOptions options;
  options.modes = kModes;
  options.compensate_head_motion = false;
  const SparseModesResult off = compute_sparse_modes(capture, options);
  CHECK(off.head.rigid_markers.empty());
  CHECK(off.model.rigid_markers.empty());
  CHECK(off.pca_frames.size() == static_cast<size_t>(capture.frame_count()));
  options.compensate_head_motion = true;  // the same stabilised capture, its 5 noisy forehead markers fitted
  const SparseModesResult on = compute_sparse_modes(capture, options);

  const double ratio_off = test::ratio_to_oracle(ds, off, kModes), ratio_on = test::ratio_to_oracle(ds, on, kModes);
  std::printf("stabilised capture (5 forehead markers, %d frames, q = %d): unexplained variance of the true motion "
              "against the oracle's: compensation off %.2fx, on %.2fx (pose smoothing ±%d frames)\n",
              capture.frame_count(), kModes, ratio_off, ratio_on, on.head.pose_smoothing);
  // Issue 13's target for this case: within 1.5x. With compensation on, the 5 markers' noise becomes pose
  // noise and the pose noise becomes modes (the issue measured 3.7x).
  CHECK(ratio_off <= 1.5);
  CHECK(ratio_off < ratio_on);

  // Tracking the stabilised capture with that model (no rigid markers): taken as stabilised too, every
  // frame tracked, and the fitted shape within the markers' noise of what they show (0.2 mm per axis).
  const MarkerTrackResult track = track_from_markers(capture, off.model);
  CHECK(track.frames.size() == off.pca_frames.size());
  std::vector<double> residuals(track.residual_rms.data(), track.residual_rms.data() + track.residual_rms.size());
  std::nth_element(residuals.begin(), residuals.begin() + residuals.size() / 2, residuals.end());
  std::printf("  tracked %zu frames with the model: median residual %.3f mm\n", track.frames.size(),
              residuals[residuals.size() / 2]);
  CHECK(residuals[residuals.size() / 2] < 0.6);
}
