// Bilinear samples of a patch, four at a time where the machine can (see patch_sampling.h).
#include "dense/patch_sampling.h"

#include <algorithm>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define DH_PATCH_AVX2 1
#endif

namespace dh {
namespace {

// The texel coordinate clamped to within a texel past the border, as the AVX2 path's max and min do it:
// not a number becomes `lo`.
inline double clamped(double x, double lo, double hi) {
  x = x > lo ? x : lo;
  return x < hi ? x : hi;
}

// One sample: the plain path, and the definition the AVX2 path follows.
inline double sample_one(const float* origin, int stride, double width, double height, double x, double y,
                         double* gx, double* gy) {
  const double fx = clamped(x, -1.0, width + 1.0) - 0.5, fy = clamped(y, -1.0, height + 1.0) - 0.5;
  // floor(fx), floor(fy) (fx, fy ≥ −1.5): truncated, then one less where truncation rounded up; cheaper
  // than std::floor without SSE4.1, and the same numbers.
  int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  x0 -= x0 > fx;
  y0 -= y0 > fy;
  const double ax = fx - x0, ay = fy - y0;
  // x0 ∈ [−2, width]: with the border, texels x0 and x0 + 1 both lie in the padded row.
  const float* row = origin + (y0 + SampledImage::kBorder) * stride + (x0 + SampledImage::kBorder);
  const double p00 = row[0], p10 = row[1], p01 = row[stride], p11 = row[stride + 1];
  *gx = (1 - ay) * (p10 - p00) + ay * (p11 - p01);
  *gy = (1 - ax) * (p01 - p00) + ax * (p11 - p10);
  return (1 - ay) * ((1 - ax) * p00 + ax * p10) + ay * ((1 - ax) * p01 + ax * p11);
}

void sample_patch_plain(const SampledImage& image, const PatchPlacement& at, const Eigen::Vector2d* offsets,
                        std::size_t begin, std::size_t n, double* value, double* d0, double* d1) {
  const Eigen::Matrix2d &A = at.A, &U = at.U;
  for (std::size_t k = begin; k < n; ++k) {
    const double ox = offsets[k].x(), oy = offsets[k].y();
    double gx, gy;
    value[k] = sample_one(image.origin(), image.stride(), image.width(), image.height(),
                          at.centre.x() + (A(0, 0) * ox + A(0, 1) * oy),
                          at.centre.y() + (A(1, 0) * ox + A(1, 1) * oy), &gx, &gy);
    d0[k] = U(0, 0) * gx + U(1, 0) * gy;  // Uᵀ ∇I
    d1[k] = U(0, 1) * gx + U(1, 1) * gy;
  }
}

#ifdef DH_PATCH_AVX2
// sample_one on four samples at once, in the same operations; the last n mod 4 by the plain path.
__attribute__((target("avx2"))) void sample_patch_avx2(const SampledImage& image, const PatchPlacement& at,
                                                       const Eigen::Vector2d* offsets, std::size_t n,
                                                       double* value, double* d0, double* d1) {
  const Eigen::Matrix2d &A = at.A, &U = at.U;
  const __m256d lo = _mm256_set1_pd(-1.0), hi_x = _mm256_set1_pd(image.width() + 1.0),
                hi_y = _mm256_set1_pd(image.height() + 1.0), half = _mm256_set1_pd(0.5),
                one = _mm256_set1_pd(1.0);
  const __m256d cx = _mm256_set1_pd(at.centre.x()), cy = _mm256_set1_pd(at.centre.y());
  const __m256d a00 = _mm256_set1_pd(A(0, 0)), a01 = _mm256_set1_pd(A(0, 1)), a10 = _mm256_set1_pd(A(1, 0)),
                a11 = _mm256_set1_pd(A(1, 1));
  const __m256d u00 = _mm256_set1_pd(U(0, 0)), u01 = _mm256_set1_pd(U(0, 1)), u10 = _mm256_set1_pd(U(1, 0)),
                u11 = _mm256_set1_pd(U(1, 1));
  const int stride = image.stride();
  const __m128i border = _mm_set1_epi32(SampledImage::kBorder), row = _mm_set1_epi32(stride),
                right = _mm_set1_epi32(1), below_right = _mm_set1_epi32(stride + 1);
  const float* origin = image.origin();
  const double* o = offsets[0].data();  // x, y of each offset in turn
  std::size_t k = 0;
  for (; k + 4 <= n; k += 4) {
    // Four offsets, (x0 y0 x1 y1) (x2 y2 x3 y3), as (x0 x1 x2 x3) and (y0 y1 y2 y3).
    const __m256d q0 = _mm256_loadu_pd(o + 2 * k), q1 = _mm256_loadu_pd(o + 2 * k + 4);
    const __m256d h0 = _mm256_permute2f128_pd(q0, q1, 0x20), h1 = _mm256_permute2f128_pd(q0, q1, 0x31);
    const __m256d ox = _mm256_unpacklo_pd(h0, h1), oy = _mm256_unpackhi_pd(h0, h1);
    const __m256d x = _mm256_add_pd(cx, _mm256_add_pd(_mm256_mul_pd(a00, ox), _mm256_mul_pd(a01, oy)));
    const __m256d y = _mm256_add_pd(cy, _mm256_add_pd(_mm256_mul_pd(a10, ox), _mm256_mul_pd(a11, oy)));
    const __m256d fx = _mm256_sub_pd(_mm256_min_pd(_mm256_max_pd(x, lo), hi_x), half);
    const __m256d fy = _mm256_sub_pd(_mm256_min_pd(_mm256_max_pd(y, lo), hi_y), half);
    const __m256d x0 = _mm256_floor_pd(fx), y0 = _mm256_floor_pd(fy);
    const __m256d ax = _mm256_sub_pd(fx, x0), ay = _mm256_sub_pd(fy, y0);
    const __m128i i = _mm_add_epi32(_mm_mullo_epi32(_mm_add_epi32(_mm256_cvttpd_epi32(y0), border), row),
                                    _mm_add_epi32(_mm256_cvttpd_epi32(x0), border));
    const __m256d p00 = _mm256_cvtps_pd(_mm_i32gather_ps(origin, i, 4));
    const __m256d p10 = _mm256_cvtps_pd(_mm_i32gather_ps(origin, _mm_add_epi32(i, right), 4));
    const __m256d p01 = _mm256_cvtps_pd(_mm_i32gather_ps(origin, _mm_add_epi32(i, row), 4));
    const __m256d p11 = _mm256_cvtps_pd(_mm_i32gather_ps(origin, _mm_add_epi32(i, below_right), 4));
    const __m256d bx = _mm256_sub_pd(one, ax), by = _mm256_sub_pd(one, ay);
    const __m256d gx =
        _mm256_add_pd(_mm256_mul_pd(by, _mm256_sub_pd(p10, p00)), _mm256_mul_pd(ay, _mm256_sub_pd(p11, p01)));
    const __m256d gy =
        _mm256_add_pd(_mm256_mul_pd(bx, _mm256_sub_pd(p01, p00)), _mm256_mul_pd(ax, _mm256_sub_pd(p11, p10)));
    const __m256d top = _mm256_add_pd(_mm256_mul_pd(bx, p00), _mm256_mul_pd(ax, p10));
    const __m256d bottom = _mm256_add_pd(_mm256_mul_pd(bx, p01), _mm256_mul_pd(ax, p11));
    _mm256_storeu_pd(value + k, _mm256_add_pd(_mm256_mul_pd(by, top), _mm256_mul_pd(ay, bottom)));
    _mm256_storeu_pd(d0 + k, _mm256_add_pd(_mm256_mul_pd(u00, gx), _mm256_mul_pd(u10, gy)));
    _mm256_storeu_pd(d1 + k, _mm256_add_pd(_mm256_mul_pd(u01, gx), _mm256_mul_pd(u11, gy)));
  }
  sample_patch_plain(image, at, offsets, k, n, value, d0, d1);
}
#endif

}  // namespace

float GreyImage::at(int x, int y) const {
  x = std::clamp(x, 0, width - 1);
  y = std::clamp(y, 0, height - 1);
  return px[static_cast<size_t>(y) * width + x];
}

SampledImage::SampledImage(const GreyImage& g)
    : width_(g.width), height_(g.height), stride_(g.width + 2 * kBorder) {
  px_.resize(static_cast<size_t>(stride_) * (height_ + 2 * kBorder));
  for (int y = -kBorder; y < height_ + kBorder; ++y)
    for (int x = -kBorder; x < width_ + kBorder; ++x)
      px_[static_cast<size_t>(y + kBorder) * stride_ + (x + kBorder)] = g.at(x, y);
}

double SampledImage::sample(double x, double y, double* gx, double* gy) const {
  return sample_one(px_.data(), stride_, width_, height_, x, y, gx, gy);
}

void sample_patch(const SampledImage& image, const PatchPlacement& at, const Eigen::Vector2d* offsets,
                  std::size_t n, double* value, double* d0, double* d1) {
#ifdef DH_PATCH_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return sample_patch_avx2(image, at, offsets, n, value, d0, d1);
#endif
  sample_patch_plain(image, at, offsets, 0, n, value, d0, d1);
}

}  // namespace dh
