// The truth of a sample dataset (`densehead synth`, sample_truth.h) as a build of that dataset sees it: for
// every viseme the build used, each model vertex's true place and where a perfect transfer would have
// matched it on that viseme's scan, in the build's head frame (truth_comparison.h measures the model with
// them: `densehead build --truth`).
//
// The frames. The model's vertices are the reference scan's, in file order, so the truth's location of
// each (an ICT triangle and barycentrics) says where it is on the true face at any viseme. The build's head
// frame is its rigid markers' reference configuration; those markers are fixed in the truth's head frame,
// so one rigid fit maps the one onto the other (a capture with no rigid markers: every marker's mean
// position, the sparse model's mean against the truth's).
#pragma once

#include <vector>

#include "dense/build_model.h"
#include "dense/truth_comparison.h"
#include "formats/scan_folder.h"
#include "synth/sample_truth.h"

namespace dh {

struct BuildTruth {
  std::vector<VisemeTruth> visemes;  // in the build's viseme order
  long off_the_scans = 0;            // perfect-transfer points with no skin in their scan (true places there)
  double frame_fit_rms_mm = 0;       // the markers' RMS after the fit of the truth's head frame onto the build's
};

// Refuses a truth that is not these scans' (before a build spends its time): a scan it lacks, another vertex
// count, vertices far from the truth's places for them (another seed). Throws dh::Error naming the scan.
void check_scans_match_truth(const std::vector<LabelledScan>& scans, const SampleTruth& truth);

// scans: the build's inputs (scanner coordinates), in its viseme order. Throws dh::Error naming the scan or
// marker when the truth is not this build's dataset: a viseme or marker it lacks, another vertex count, a
// scan whose vertices lie far from the truth's (another seed), markers that the head-frame fit cannot map.
BuildTruth build_truth(const BuildResult& build, const std::vector<LabelledScan>& scans, const SampleTruth& truth);

}  // namespace dh
