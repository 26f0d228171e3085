// Does the model close the lips? Every viseme rebuilt through the dense model (mean + modes · α_i) and its
// registered scan, each seen from the front (front_view.h); the measure is how much background the face
// encloses around the mouth (in the box of the reference viseme's opening, /a/, grown by a margin), as a
// share of /a/'s: 0 = closed, 1 = as open as /a/. A viewer judges a talking head's /p b m/ by exactly this.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/front_view.h"

namespace dh {

struct MouthOpeningOptions {
  double pixel_mm = 0.25;         // measurement resolution (in the opening's box)
  double margin_mm = 4;           // the box grown by this much: the enclosed background there is measured
  double search_pixel_mm = 0.5;   // finding the opening over the whole face
  double image_pixel_mm = 0.5;    // the pictures kept for the report (whole face)
  bool keep_images = true;
};

struct VisemeOpening {
  std::string label;
  double model_open = 0;  // background area inside the reference opening's box / the reference's, model
  double scan_open = 0;   // the same for the viseme's registered scan (what the model should show)
  Image model_view, scan_view;  // front views of the whole face (when kept)
};

struct MouthOpeningResult {
  FrontViewFrame frame;
  ViewBox opening_box;             // the reference model's mouth opening (view coordinates, mm)
  double reference_area_mm2 = 0;   // its background area, model; 0 = the reference shows no opening
  double reference_scan_area_mm2 = 0;
  std::vector<VisemeOpening> visemes;
};

struct OpeningViseme {
  std::string label;
  Eigen::MatrixX3d model_shape;                  // V × 3, the model at the viseme's α (head frame, mm)
  const RowMatrixX3f* scan_positions = nullptr;  // registered scan, head frame
  const RowMatrixX3i* scan_triangles = nullptr;
};

// `model_triangles`: the model's (reference) topology; `mouth_centre`: a point at the mouth (head frame),
// e.g. where the modes move the face most. `reference` indexes `visemes`.
MouthOpeningResult measure_mouth_openings(const std::vector<OpeningViseme>& visemes, int reference,
                                          const RowMatrixX3i& model_triangles, const FrontViewFrame& frame,
                                          const Eigen::Vector3d& mouth_centre, const MouthOpeningOptions& options = {});

// Where the dense modes move the face most: the centroid of the 2 % of vertices with the largest
// Σ_k σ_k² ‖u_k(v)‖² (modes 3V × q, mm per unit α; sigma q).
Eigen::Vector3d most_moving_centroid(const Eigen::MatrixX3d& mean, const Eigen::MatrixXd& modes,
                                     const Eigen::VectorXd& sigma);

}  // namespace dh
