// CPU front view of a mesh (see front_view.h).
#include "common/front_view.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "common/error.h"

namespace dh {
namespace {

constexpr float kBackground = -std::numeric_limits<float>::infinity();

struct Basis {
  Eigen::Vector3d right, up, axis;
};

Basis basis_of(const FrontViewFrame& f) {
  Basis b;
  b.axis = f.axis.normalized();
  b.up = (f.up - f.up.dot(b.axis) * b.axis).normalized();
  b.right = b.up.cross(b.axis);
  return b;
}

}  // namespace

Eigen::Vector2d FrontViewFrame::project(const Eigen::Vector3d& p) const {
  const Basis b = basis_of(*this);
  return {p.dot(b.right), p.dot(b.up)};
}

ViewBox view_bounds(const Eigen::MatrixX3d& positions, const FrontViewFrame& frame, double margin_mm) {
  const Basis b = basis_of(frame);
  ViewBox box{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
              std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    const Eigen::Vector3d p = positions.row(v).transpose();
    box.x_min = std::min(box.x_min, p.dot(b.right)), box.x_max = std::max(box.x_max, p.dot(b.right));
    box.y_min = std::min(box.y_min, p.dot(b.up)), box.y_max = std::max(box.y_max, p.dot(b.up));
  }
  box.x_min -= margin_mm, box.x_max += margin_mm, box.y_min -= margin_mm, box.y_max += margin_mm;
  return box;
}

// Rasterises each triangle over its pixel bounds with edge functions (pixel centres), keeping the nearest
// surface; the shade is the triangle's |cos| to the axis (two-sided: scans need not be consistently wound).
FrontView render_front_view(const Eigen::MatrixX3d& positions, const RowMatrixX3i& triangles,
                            const FrontViewFrame& frame, const ViewBox& box, double pixel_mm) {
  if (box.empty() || !(pixel_mm > 0)) throw Error("front view: empty window or pixel size");
  FrontView view;
  view.frame = frame;
  view.box = box;
  view.pixel_mm = pixel_mm;
  view.width = std::max(1, static_cast<int>(std::ceil((box.x_max - box.x_min) / pixel_mm)));
  view.height = std::max(1, static_cast<int>(std::ceil((box.y_max - box.y_min) / pixel_mm)));
  if (static_cast<double>(view.width) * view.height > 64e6) throw Error("front view: window too large");
  view.depth.assign(static_cast<size_t>(view.width) * view.height, kBackground);
  view.shade.assign(view.depth.size(), 0.0f);
  const Basis b = basis_of(frame);
  // Pixel coordinates: column = (x − x_min) / pixel, row = (y_max − y) / pixel; centres at +0.5.
  std::vector<Eigen::Vector3d> projected(positions.rows());
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    const Eigen::Vector3d p = positions.row(v).transpose();
    projected[v] = {(p.dot(b.right) - box.x_min) / pixel_mm, (box.y_max - p.dot(b.up)) / pixel_mm, p.dot(b.axis)};
  }
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d &p0 = projected[triangles(f, 0)], &p1 = projected[triangles(f, 1)],
                          &p2 = projected[triangles(f, 2)];
    const double area = (p1.x() - p0.x()) * (p2.y() - p0.y()) - (p1.y() - p0.y()) * (p2.x() - p0.x());
    if (std::abs(area) < 1e-12) continue;  // seen edge-on
    const Eigen::Vector3d n = (positions.row(triangles(f, 1)) - positions.row(triangles(f, 0)))
                                  .cross(positions.row(triangles(f, 2)) - positions.row(triangles(f, 0)))
                                  .transpose();
    const float shade = static_cast<float>(std::abs(n.normalized().dot(b.axis)));
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p0.x(), p1.x(), p2.x()}))));
    const int x1 = std::min(view.width - 1, static_cast<int>(std::ceil(std::max({p0.x(), p1.x(), p2.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p0.y(), p1.y(), p2.y()}))));
    const int y1 = std::min(view.height - 1, static_cast<int>(std::ceil(std::max({p0.y(), p1.y(), p2.y()}))));
    // Edge function k at pixel centre (px, py): w_k = ea_k + eb_k px + ec_k py, linear in px on a row,
    // so each row's covered span is an interval: cost follows the covered pixels, not the bounding box (long
    // thin triangles seen edge-on at the face's sides have large boxes).
    const Eigen::Vector3d* q[3] = {&p0, &p1, &p2};
    double ea[3], eb[3], ec[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d &u = *q[(k + 1) % 3], &w = *q[(k + 2) % 3];
      // ((u.x − px)(w.y − py) − (u.y − py)(w.x − px)) / area
      ea[k] = (u.x() * w.y() - u.y() * w.x()) / area;
      eb[k] = (u.y() - w.y()) / area;
      ec[k] = (w.x() - u.x()) / area;
    }
    for (int y = y0; y <= y1; ++y) {
      const double py = y + 0.5;
      double lo = x0 + 0.5, hi = x1 + 0.5;
      for (int k = 0; k < 3 && lo <= hi; ++k) {
        const double base = ea[k] + ec[k] * py;  // w_k = base + eb_k px ≥ 0
        if (eb[k] > 0) lo = std::max(lo, -base / eb[k]);
        else if (eb[k] < 0) hi = std::min(hi, -base / eb[k]);
        else if (base < 0) hi = lo - 1;
      }
      if (lo > hi) continue;
      const int xa = std::max(x0, static_cast<int>(std::ceil(lo - 0.5))), xb = std::min(x1, static_cast<int>(std::floor(hi - 0.5)));
      for (int x = xa; x <= xb; ++x) {
        const double px = x + 0.5;
        const double w0 = ea[0] + eb[0] * px + ec[0] * py, w1 = ea[1] + eb[1] * px + ec[1] * py, w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;  // rounding at the span's ends
        const float z = static_cast<float>(w0 * p0.z() + w1 * p1.z() + w2 * p2.z());
        const size_t i = static_cast<size_t>(y) * view.width + x;
        if (z > view.depth[i]) view.depth[i] = z, view.shade[i] = shade;
      }
    }
  }
  return view;
}

Image FrontView::to_image() const {
  Image image;
  image.width = width, image.height = height, image.channels = 1;
  image.pixels.resize(shade.size());
  for (size_t i = 0; i < shade.size(); ++i)
    image.pixels[i] = static_cast<std::uint8_t>(std::lround(depth[i] > kBackground ? 40 + 215 * shade[i] : 0));
  return image;
}

namespace {

// The background's 4-connected components: per pixel its component (-1 for face pixels), per component
// whether it reaches the window's border (the outside of the face; the rest is enclosed by it).
struct BackgroundComponents {
  std::vector<int> label;
  std::vector<std::uint8_t> reaches_border;
};

BackgroundComponents background_components(const FrontView& view) {
  const int W = view.width, H = view.height;
  BackgroundComponents c;
  c.label.assign(static_cast<size_t>(W) * H, -1);
  auto fill = [&](int sx, int sy, int id) {
    std::vector<std::pair<int, int>> stack{{sx, sy}};
    c.label[static_cast<size_t>(sy) * W + sx] = id;
    while (!stack.empty()) {
      const auto [x, y] = stack.back();
      stack.pop_back();
      if (x == 0 || y == 0 || x == W - 1 || y == H - 1) c.reaches_border[id] = 1;
      const int nx[4] = {x + 1, x - 1, x, x}, ny[4] = {y, y, y + 1, y - 1};
      for (int k = 0; k < 4; ++k) {
        if (nx[k] < 0 || ny[k] < 0 || nx[k] >= W || ny[k] >= H) continue;
        const size_t i = static_cast<size_t>(ny[k]) * W + nx[k];
        if (c.label[i] == -1 && !view.covered(nx[k], ny[k])) c.label[i] = id, stack.emplace_back(nx[k], ny[k]);
      }
    }
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (c.label[static_cast<size_t>(y) * W + x] == -1 && !view.covered(x, y)) {
        c.reaches_border.push_back(0);
        fill(x, y, static_cast<int>(c.reaches_border.size()) - 1);
      }
  return c;
}

Eigen::Vector2d pixel_centre(const FrontView& view, int x, int y) {
  return {view.box.x_min + (x + 0.5) * view.pixel_mm, view.box.y_max - (y + 0.5) * view.pixel_mm};
}

bool inside(const ViewBox& box, const Eigen::Vector2d& p) {
  return p.x() >= box.x_min && p.x() <= box.x_max && p.y() >= box.y_min && p.y() <= box.y_max;
}

}  // namespace

// Of the enclosed components, the one with a pixel nearest to `near` wins.
ViewBox enclosed_background_box(const FrontView& view, const Eigen::Vector2d& near) {
  const double inf = std::numeric_limits<double>::infinity(), half = 0.5 * view.pixel_mm;
  const BackgroundComponents c = background_components(view);
  std::vector<ViewBox> bounds(c.reaches_border.size(), ViewBox{inf, -inf, inf, -inf});
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      const int id = c.label[static_cast<size_t>(y) * view.width + x];
      if (id < 0 || c.reaches_border[id]) continue;
      ViewBox& b = bounds[id];
      const Eigen::Vector2d p = pixel_centre(view, x, y);
      b.x_min = std::min(b.x_min, p.x() - half), b.x_max = std::max(b.x_max, p.x() + half);
      b.y_min = std::min(b.y_min, p.y() - half), b.y_max = std::max(b.y_max, p.y() + half);
    }
  ViewBox best;
  double best_distance = inf;
  for (size_t id = 0; id < bounds.size(); ++id) {
    if (c.reaches_border[id]) continue;
    const ViewBox& b = bounds[id];
    // Distance from `near` to the component's box (0 inside): a cheap stand-in for its nearest pixel.
    const double dx = std::max({b.x_min - near.x(), 0.0, near.x() - b.x_max});
    const double dy = std::max({b.y_min - near.y(), 0.0, near.y() - b.y_max});
    const double d = std::hypot(dx, dy);
    if (d < best_distance) best_distance = d, best = b;
  }
  return best;
}

double background_area_near(const FrontView& view, const ViewBox& box) {
  const BackgroundComponents c = background_components(view);
  std::vector<std::uint8_t> counts(c.reaches_border.size(), 0);
  for (size_t id = 0; id < counts.size(); ++id) counts[id] = !c.reaches_border[id];
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      const int id = c.label[static_cast<size_t>(y) * view.width + x];
      if (id >= 0 && inside(box, pixel_centre(view, x, y))) counts[id] = 1;
    }
  long count = 0;
  for (int id : c.label) count += id >= 0 && counts[id];
  return static_cast<double>(count) * view.pixel_mm * view.pixel_mm;
}

}  // namespace dh
