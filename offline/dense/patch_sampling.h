// Bilinear samples of a grey texture over a patch of points, with their derivatives along a slide: the
// texture slide's inner loop (texture_slide.h), a few hundred million samples per build.
//
// A patch is n offsets o_k (mm, on the reference's tangent plane); its samples lie at u_k = c + A o_k
// (texels) and move with a slide t (mm) by U t. Each sample gives its value I(u_k) and its derivative by
// the slide, Uᵀ ∇I(u_k). On x86-64 with AVX2, four samples at a time (gathered texels); the plain loop gives
// the same numbers, operation for operation (no fused multiply–add, the same clamps and floors).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "common/huge_page_allocator.h"

namespace dh {

// Texels of one level, in buffers of 4 MB at 1024² (huge_page_allocator.h).
using Texels = std::vector<float, HugePageAllocator<float>>;

// A grey image in 0..1, texel centres at (i + ½, j + ½).
struct GreyImage {
  int width = 0, height = 0;
  Texels px;

  float at(int x, int y) const;  // clamped to the border
};

// A grey image to sample: its border repeated twice around it, so that the bilinear lookups read it
// without clamping each texel (the same values as clamping would). Texel indices must fit an int
// (images up to 46 000² texels).
class SampledImage {
 public:
  SampledImage() = default;
  explicit SampledImage(const GreyImage& g);

  // Bilinear value at texel coordinates (x, y), and its gradient (per texel). Coordinates past the border
  // by more than a texel, or not numbers, read the border's colour.
  double sample(double x, double y, double* gx, double* gy) const;

  int width() const { return width_; }
  int height() const { return height_; }
  int stride() const { return stride_; }
  // Texel (x, y) is origin()[(y + border) · stride + x + border].
  const float* origin() const { return px_.data(); }
  static constexpr int kBorder = 2;

 private:
  int width_ = 0, height_ = 0, stride_ = 0;
  Texels px_;
};

// Where a patch's samples lie: u_k = centre + A o_k (texels), and d u_k / d t = U (texels per mm).
struct PatchPlacement {
  Eigen::Vector2d centre;
  Eigen::Matrix2d A, U;
};

// Samples `image` at the n points of `offsets` placed by `at`: value[k], and the derivative of value[k] by
// the slide in d0[k], d1[k] (each array n long).
void sample_patch(const SampledImage& image, const PatchPlacement& at, const Eigen::Vector2d* offsets,
                  std::size_t n, double* value, double* d0, double* d1);

}  // namespace dh
