// Ray–mesh intersection with Embree 3: one BVH per mesh, nearest hit along a ray (thread-safe queries).
#pragma once

#include <Eigen/Core>
#include <limits>

#include "common/mesh.h"

struct RTCDeviceTy;
struct RTCSceneTy;

namespace dh {

class RayCaster {
 public:
  // positions: V × 3, triangles: F × 3 (same frame as the rays), F ≥ 1, indices in [0, V). Throws dh::Error
  // otherwise, and when Embree cannot allocate.
  RayCaster(const RowMatrixX3f& positions, const RowMatrixX3i& triangles);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // Nearest hit of origin + t·direction for t in (0, max_t]; direction need not be unit (t is in its
  // units). Returns t, or +inf when nothing is hit. `triangle` gets the triangle id when given.
  float intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float max_t,
                  int* triangle = nullptr) const;
  // The crossing of the line origin + t·direction nearest to the origin, either way, |t| ≤ max_t: signed t,
  // or NaN when the line meets nothing there (an origin on the surface crosses it at t = 0). `triangle`
  // gets the crossed triangle when given.
  float nearest_crossing(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float max_t,
                         int* triangle = nullptr) const;

 private:
  RTCDeviceTy* device_ = nullptr;
  RTCSceneTy* scene_ = nullptr;
};

}  // namespace dh
