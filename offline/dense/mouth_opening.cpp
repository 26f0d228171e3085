// Mouth openings of the rebuilt visemes (see mouth_opening.h).
#include "dense/mouth_opening.h"

#include <algorithm>
#include <numeric>

namespace dh {
namespace {

Eigen::MatrixX3d to_double(const RowMatrixX3f& p) { return p.cast<double>(); }

}  // namespace

Eigen::Vector3d most_moving_centroid(const Eigen::MatrixX3d& mean, const Eigen::MatrixXd& modes,
                                     const Eigen::VectorXd& sigma) {
  const Eigen::Index V = mean.rows();
  std::vector<double> motion(V, 0.0);
  for (Eigen::Index v = 0; v < V; ++v)
    for (Eigen::Index k = 0; k < modes.cols(); ++k)
      motion[v] += sigma[k] * sigma[k] * modes.block<3, 1>(3 * v, k).squaredNorm();
  std::vector<Eigen::Index> order(V);
  std::iota(order.begin(), order.end(), 0);
  const Eigen::Index top = std::max<Eigen::Index>(1, V / 50);
  std::partial_sort(order.begin(), order.begin() + top, order.end(),
                    [&](Eigen::Index a, Eigen::Index b) { return motion[a] > motion[b]; });
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < top; ++i) c += mean.row(order[i]).transpose();
  return c / static_cast<double>(top);
}

MouthOpeningResult measure_mouth_openings(const std::vector<OpeningViseme>& visemes, int reference,
                                          const RowMatrixX3i& model_triangles, const FrontViewFrame& frame,
                                          const Eigen::Vector3d& mouth_centre, const MouthOpeningOptions& opt) {
  MouthOpeningResult r;
  r.frame = frame;
  const OpeningViseme& ref = visemes[reference];
  const ViewBox face_box = view_bounds(ref.model_shape, frame, 2.0);
  // The opening is found around the whole face (an opening touching the window's border would not count
  // as enclosed), at a coarser resolution; then every shape is measured in its box (plus a margin).
  const FrontView ref_view = render_front_view(ref.model_shape, model_triangles, frame, face_box, opt.search_pixel_mm);
  r.opening_box = enclosed_background_box(ref_view, frame.project(mouth_centre));
  if (r.opening_box.empty()) return r;
  // Measured in the opening's box grown by a margin: where closed lips meet is near the top of /a/'s
  // opening, and a slit left there may lie partly above it (measured on the unseen-lips variant: a slit along
  // the whole lip line 0.5–2 mm above the box, 1.2 mm² of it inside the box and 7.7 mm² in all).
  const double g = opt.margin_mm;
  const ViewBox window{r.opening_box.x_min - g, r.opening_box.x_max + g, r.opening_box.y_min - g,
                       r.opening_box.y_max + g};
  auto open_area = [&](const Eigen::MatrixX3d& x, const RowMatrixX3i& t) {
    return background_area_near(render_front_view(x, t, frame, window, opt.pixel_mm), r.opening_box);
  };
  r.reference_area_mm2 = open_area(ref.model_shape, model_triangles);
  r.reference_scan_area_mm2 = open_area(to_double(*ref.scan_positions), *ref.scan_triangles);
  for (const OpeningViseme& v : visemes) {
    VisemeOpening o;
    o.label = v.label;
    const Eigen::MatrixX3d scan = to_double(*v.scan_positions);
    o.model_open = open_area(v.model_shape, model_triangles) / r.reference_area_mm2;
    o.scan_open = r.reference_scan_area_mm2 > 0 ? open_area(scan, *v.scan_triangles) / r.reference_scan_area_mm2 : 0;
    if (opt.keep_images) {
      o.model_view = render_front_view(v.model_shape, model_triangles, frame, face_box, opt.image_pixel_mm).to_image();
      o.scan_view = render_front_view(scan, *v.scan_triangles, frame, face_box, opt.image_pixel_mm).to_image();
    }
    r.visemes.push_back(std::move(o));
  }
  return r;
}

}  // namespace dh
