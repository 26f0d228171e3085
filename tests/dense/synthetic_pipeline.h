// The fixture the paper-§4 tests on the synthetic face share (tests/dense/synthetic_face.h): the synthetic
// set, its sparse triangulation, every scan fitted (ICP), registered to the head frame, transferred onto
// scan 0 and densified. Built once per process, on first use (pipeline()); the test files that use it run
// as one CTest entry (`// ctest: one-process, group=synthetic-face`), so it is built once per test run.
#pragma once

#include <vector>

#include "dense/densify.h"
#include "dense/normal_transfer.h"
#include "dense/sparse_scan_fit.h"
#include "dense/sparse_triangulation.h"
#include "dense/synthetic_face.h"

namespace dh::test {

struct Pipeline {
  SyntheticSet set;
  SparseTriangulationResult tri;
  std::vector<ScanFitResult> fits;
  std::vector<RowMatrixX3f> registered;  // scans in the head frame
  MatchedVisemes matched;
  DensifyResult dense;
  Eigen::MatrixXd alpha;
};

const Pipeline& pipeline();

// The fixture's transfer input again (reference 0), each viseme named "scan_<j>".
std::vector<TransferViseme> transfer_input(const Pipeline& p);

double median(std::vector<double> v);

}  // namespace dh::test
