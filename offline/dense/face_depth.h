// FaceDepth: the face's hindmost surface seen from the front over the shapes the modes reach (the mean and
// ±radius σ along each mode), in a window of the view: where the face covers a pixel in any of those
// shapes, a part's vertex less than `margin` behind that surface is pushed back along the view axis, so
// that no head part (the mouth cavity, the eye sockets) shows through the cheeks, lips or lids.
#pragma once

#include <Eigen/Core>

#include "common/dense_model.h"
#include "common/front_view.h"

namespace dh {

class FaceDepth {
 public:
  FaceDepth(const DenseModel& face, const FrontViewFrame& view, const ViewBox& box, double radius);
  // p moved back along the view axis until it is `margin` behind the face (unchanged where nothing covers it).
  Eigen::Vector3d behind(const Eigen::Vector3d& p, double margin) const;

 private:
  static constexpr double kPixelMm = 0.5;
  FrontViewFrame view_;
  FrontView hindmost_;
};

}  // namespace dh
