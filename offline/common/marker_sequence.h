// MarkerSequence: the one in-memory form of a marker capture, whatever file it came from (C3D, TRC, CSV).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/huge_pages.h"

namespace dh {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMatrixXu8 = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct MarkerSequence {
  std::vector<std::string> labels;  // N marker names
  double rate_hz = 120.0;           // frames per second
  RowMatrixXf positions;            // T × 3N, mm; row t = x0 y0 z0 x1 y1 z1 …; 0 where not observed
  RowMatrixXu8 observed;            // T × N, 1 = marker seen in that frame, 0 = missing

  int frame_count() const { return static_cast<int>(positions.rows()); }
  int marker_count() const { return static_cast<int>(labels.size()); }
  Eigen::Vector3f position(int frame, int marker) const {
    return positions.block<1, 3>(frame, 3 * marker).transpose();
  }
  bool is_observed(int frame, int marker) const { return observed(frame, marker) != 0; }

  // Allocates T × N, everything missing. The positions (~100 MB at an hour's capture) on huge pages where the
  // kernel gives them (huge_pages.h): filling them is most of reading a C3D file otherwise.
  static MarkerSequence with_size(int frames, std::vector<std::string> labels, double rate_hz) {
    MarkerSequence s;
    s.labels = std::move(labels);
    s.rate_hz = rate_hz;
    const int n = static_cast<int>(s.labels.size());
    s.positions.resize(frames, 3 * n);
    s.observed.resize(frames, n);
    advise_huge_pages(s.positions.data(), sizeof(float) * static_cast<std::size_t>(s.positions.size()));
    advise_huge_pages(s.observed.data(), static_cast<std::size_t>(s.observed.size()));
    s.positions.setZero();
    s.observed.setZero();
    return s;
  }
};

}  // namespace dh
