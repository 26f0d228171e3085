// Closest points on a triangle mesh (dense/closest_point.h): the BVH against brute force on the ICT face.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

#include "dense/closest_point.h"
#include "dense/synthetic_face.h"

using namespace dh;

TEST_CASE("closest point BVH agrees with brute force") {
  const auto& face = test::ict_face();
  const TriangleBvh bvh(face.neutral, face.triangles);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3f p = face.neutral.row(trial * 37 % face.neutral.rows()).transpose() +
                              Eigen::Vector3f(u(rng), u(rng), u(rng)) * 20.0f;
    const ClosestPointHit hit = bvh.closest(p);
    float best = std::numeric_limits<float>::infinity();
    for (int f = 0; f < face.triangles.rows(); ++f) {
      Eigen::Vector3f b;
      const Eigen::Vector3f q = closest_point_on_triangle(p, face.neutral.row(face.triangles(f, 0)),
                                                          face.neutral.row(face.triangles(f, 1)),
                                                          face.neutral.row(face.triangles(f, 2)), &b);
      best = std::min(best, (q - p).squaredNorm());
    }
    REQUIRE(hit.triangle >= 0);
    CHECK(std::sqrt(hit.distance_squared) == doctest::Approx(std::sqrt(best)).epsilon(1e-5));
  }
}
