// Eyeballs for a face scanned with open eyes (issue 14): one sphere behind each eye opening, sized to cover
// the opening seen from the front and pushed back until every rim vertex lies on or outside it (the lids
// rest on the eyeball and nothing pokes through them). Looking straight ahead (the view axis), with a
// procedural sclera, iris and pupil in its vertex colours, and a dark socket behind it. Fixed to the head
// (no modes move the eyes).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/dense_model.h"
#include "common/front_view.h"

namespace dh {

struct EyeballOptions {
  double min_radius_mm = 12;        // an adult eyeball; larger when the opening is wider than 2r − margin
  double cover_margin_mm = 1.5;     // the sphere's silhouette reaches this far beyond the opening's corners
  double lid_gap_mm = 0.2;          // every rim vertex at least this far outside the sphere
  double iris_radius_mm = 5.9, pupil_radius_mm = 2.0;
  // The socket behind each eyeball (seen past it from the side): a concentric sphere this much larger,
  // kept this far behind the face.
  double socket_gap_mm = 2.5, socket_margin_mm = 1.5;
  Eigen::Vector3f iris_colour{0.16f, 0.09f, 0.045f};  // linear RGB, a brown iris
};

struct Eyeballs {
  ModelPart part;                        // both eyes, one mesh
  std::vector<Eigen::Vector3d> centres;  // per eye (model coordinates, mm)
  std::vector<double> radii;
  std::string message;
};

// `loops`: the eye openings of `face` (face vertex indices), e.g. FaceOpenings::eyes. The part has the face's
// q modes, all zero.
Eyeballs build_eyeballs(const DenseModel& face, const std::vector<std::vector<int>>& loops, const FrontViewFrame& frame,
                        const EyeballOptions& options = {});

}  // namespace dh
