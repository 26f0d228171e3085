// Helpers shared by the synth tests: option presets and a small nearest-neighbour grid.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include "synth/sample_dataset.h"

namespace dh::test {

inline std::filesystem::path assets_dir() { return std::filesystem::path(DENSEHEAD_SOURCE_DIR) / "assets"; }

inline std::filesystem::path output_dir(const std::string& name) {
  const auto dir = std::filesystem::path(DENSEHEAD_TEST_OUTPUT_DIR) / "synth" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A short sequence, optionally without scans: keeps the tests fast (also under the sanitizers).
inline SynthOptions short_options(int frames = 1200, bool scans = false) {
  SynthOptions o;
  o.assets_dir = assets_dir();
  o.frames = frames;
  o.scans = scans;
  o.texture_size = 128;
  return o;
}

// Points hashed into cubes of `cell` mm; nearest() looks at the 27 cubes around a query, so it is exact for
// distances up to `cell` and returns +inf beyond.
class PointGrid {
 public:
  PointGrid(const RowMatrixX3f& points, double cell) : points_(points), cell_(cell) {
    for (Eigen::Index i = 0; i < points.rows(); ++i) cells_[key(points.row(i).transpose().cast<double>())].push_back(static_cast<int>(i));
  }
  double nearest(const Eigen::Vector3d& p) const {
    double best = std::numeric_limits<double>::infinity();
    const long x = static_cast<long>(std::floor(p.x() / cell_)), y = static_cast<long>(std::floor(p.y() / cell_)),
               z = static_cast<long>(std::floor(p.z() / cell_));
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(pack(x + dx, y + dy, z + dz));
          if (it == cells_.end()) continue;
          for (int i : it->second) best = std::min(best, (points_.row(i).transpose().cast<double>() - p).norm());
        }
    return best <= cell_ ? best : std::numeric_limits<double>::infinity();
  }

 private:
  static long long pack(long x, long y, long z) {
    return ((x + 100000LL) * 200003LL + (y + 100000LL)) * 200003LL + (z + 100000LL);
  }
  long long key(const Eigen::Vector3d& p) const {
    return pack(static_cast<long>(std::floor(p.x() / cell_)), static_cast<long>(std::floor(p.y() / cell_)),
                static_cast<long>(std::floor(p.z() / cell_)));
  }
  const RowMatrixX3f& points_;
  double cell_;
  std::unordered_map<long long, std::vector<int>> cells_;
};

}  // namespace dh::test
