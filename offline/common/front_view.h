// A front view of a face mesh on the CPU: orthographic projection along the face's frontal axis, z-buffer,
// flat two-sided shading. What the build report shows (every viseme rebuilt through the model beside its
// scan), what measures whether the lips close (the background left around the /a/ mouth opening's box),
// and what the synthetic scanner cannot see (the lips' inner surfaces behind closed lips).
// No GPU: the offline stage and its tests run without one; the engine renders what the user watches.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/mesh.h"

namespace dh {

// View frame: `axis` points from the face towards the viewer, `up` is made orthogonal to it.
struct FrontViewFrame {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  // View coordinates (mm) of a point: x to the viewer's right, y up (image rows run down).
  Eigen::Vector2d project(const Eigen::Vector3d& p) const;
};

// A rectangle in view coordinates (mm).
struct ViewBox {
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  bool empty() const { return !(x_max > x_min && y_max > y_min); }
};

struct FrontView {
  FrontViewFrame frame;
  ViewBox box;            // the window rendered
  double pixel_mm = 0.25;
  int width = 0, height = 0;
  std::vector<float> depth;  // width × height, row 0 at the top: distance towards the viewer; -inf = background
  std::vector<float> shade;  // width × height, |cos| between the surface normal and the axis, 0 on background

  bool covered(int x, int y) const { return depth[static_cast<size_t>(y) * width + x] > -1e30f; }
  Image to_image() const;  // 8-bit grey (background black)
};

// Renders `positions` (V × 3, mm) with `triangles` in the window `box` of `frame` at `pixel_mm` per pixel.
FrontView render_front_view(const Eigen::MatrixX3d& positions, const RowMatrixX3i& triangles,
                            const FrontViewFrame& frame, const ViewBox& box, double pixel_mm);

// View-coordinate bounds of `positions`, grown by `margin_mm`.
ViewBox view_bounds(const Eigen::MatrixX3d& positions, const FrontViewFrame& frame, double margin_mm = 0);

// The background region enclosed by the face (not connected to the window's border) nearest to `near`
// (view coordinates): the mouth opening when `near` is the mouth's centre. Its bounding box; empty when the
// view has no enclosed background.
ViewBox enclosed_background_box(const FrontView& view, const Eigen::Vector2d& near);

// The background of `view` that is enclosed by the face (not connected to the window's border) or connected
// to a pixel inside `box`, as an area in mm²: an opening at `box` with whatever of it spills out of the box.
double background_area_near(const FrontView& view, const ViewBox& box);

}  // namespace dh
