// The openings of a face mesh, told apart: its border, the mouth, the eyes and the scanner's holes. Each is
// a boundary loop (common/mesh_boundary.h); what the head parts do with it differs (head_parts.h): the
// mouth gets a cavity and teeth, the eyes eyeballs, the holes smooth patches, the border nothing.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/front_view.h"
#include "common/mesh.h"
#include "common/mesh_boundary.h"

namespace dh {

struct FaceOpeningOptions {
  double min_mouth_mm = 10;          // the mouth loop is at least this wide
  double min_eye_mm = 12, max_eye_mm = 60;  // an eye opening's width (view x), mm
  double min_eye_height_mm = 25;     // an eye's centre lies at least this far above the mouth's (view y)
  double max_hole_perimeter_mm = 60; // longer loops that are neither mouth nor eye are left open
};

struct FaceOpenings {
  std::vector<BoundaryLoop> loops;  // every boundary loop of the mesh
  std::vector<double> perimeter_mm, width_mm;  // per loop: length, and extent along the view's x
  int border = -1;                  // the loop of largest extent (the scan's edge), −1 for a closed mesh
  int mouth = -1;                   // −1: no mouth opening (closed lips in the reference)
  std::vector<int> eyes;            // 0 or 2 loops, the viewer's left eye first
  std::vector<int> holes;           // the scanner's holes: every other loop up to the perimeter bound
  std::vector<int> left_open;       // loops that are none of these (too long for a hole)
};

// `mouth_centre`: a point at the mouth (e.g. most_moving_centroid of the modes); `frame`: the front view
// (axis towards the viewer, up).
FaceOpenings find_face_openings(const RowMatrixX3f& positions, const RowMatrixX3i& triangles,
                                const Eigen::Vector3d& mouth_centre, const FrontViewFrame& frame,
                                const FaceOpeningOptions& options = {});

}  // namespace dh
