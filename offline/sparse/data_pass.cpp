// The streaming pass of data_pass.h. Frames are taken four at a time so each row of U and of B is loaded
// once per four frames; the inner loops over kp are fixed-length for the common widths (q + 1 <= 16) and
// compiled twice, for AVX2+FMA and for the baseline ISA, chosen at run time (the build has no -march).
#include "sparse/data_pass.h"

#include <algorithm>
#include <cassert>
#include <vector>

namespace dh {
namespace {

constexpr int kFrameBlock = 4;

// Four doubles, GCC/Clang vector extension: one AVX register, or two SSE2 registers on the baseline ISA.
// aligned(8) so rows of U and B need no particular alignment; may_alias as it reads double arrays.
typedef double v4d __attribute__((vector_size(32), aligned(8), may_alias));

template <int KP>
inline __attribute__((always_inline)) void pass_fixed(const float* data, int D, int begin, int end,
                                                      const double* U, double* B,
                                                      const PassFrameFunction& frame) {
  constexpr int W = KP / 4;  // vectors per row
  alignas(64) double z[kFrameBlock][KP];
  alignas(64) double a[kFrameBlock][KP];
  int t = begin;
  for (; t + kFrameBlock <= end; t += kFrameBlock) {
    const float* y0 = data + static_cast<long>(t) * D;
    const float* y1 = y0 + D;
    const float* y2 = y1 + D;
    const float* y3 = y2 + D;
    v4d z0[W] = {}, z1[W] = {}, z2[W] = {}, z3[W] = {};
    for (int j = 0; j < D; ++j) {
      const v4d* u = reinterpret_cast<const v4d*>(U + static_cast<long>(j) * KP);
      const double v0 = y0[j], v1 = y1[j], v2 = y2[j], v3 = y3[j];
      for (int w = 0; w < W; ++w) {
        const v4d uw = u[w];
        z0[w] += v0 * uw;
        z1[w] += v1 * uw;
        z2[w] += v2 * uw;
        z3[w] += v3 * uw;
      }
    }
    for (int w = 0; w < W; ++w)
      for (int k = 0; k < 4; ++k) {
        z[0][4 * w + k] = z0[w][k];
        z[1][4 * w + k] = z1[w][k];
        z[2][4 * w + k] = z2[w][k];
        z[3][4 * w + k] = z3[w][k];
      }
    for (int f = 0; f < kFrameBlock; ++f) frame(t + f, z[f], a[f]);
    v4d a0[W], a1[W], a2[W], a3[W];
    for (int w = 0; w < W; ++w)
      for (int k = 0; k < 4; ++k) {
        a0[w][k] = a[0][4 * w + k];
        a1[w][k] = a[1][4 * w + k];
        a2[w][k] = a[2][4 * w + k];
        a3[w][k] = a[3][4 * w + k];
      }
    for (int j = 0; j < D; ++j) {
      v4d* b = reinterpret_cast<v4d*>(B + static_cast<long>(j) * KP);
      const double v0 = y0[j], v1 = y1[j], v2 = y2[j], v3 = y3[j];
      for (int w = 0; w < W; ++w) b[w] += v0 * a0[w] + v1 * a1[w] + v2 * a2[w] + v3 * a3[w];
    }
  }
  for (; t < end; ++t) {
    const float* y = data + static_cast<long>(t) * D;
    v4d zz[W] = {};
    for (int j = 0; j < D; ++j) {
      const v4d* u = reinterpret_cast<const v4d*>(U + static_cast<long>(j) * KP);
      const double v = y[j];
      for (int w = 0; w < W; ++w) zz[w] += v * u[w];
    }
    for (int w = 0; w < W; ++w)
      for (int k = 0; k < 4; ++k) z[0][4 * w + k] = zz[w][k];
    frame(t, z[0], a[0]);
    v4d aa[W];
    for (int w = 0; w < W; ++w)
      for (int k = 0; k < 4; ++k) aa[w][k] = a[0][4 * w + k];
    for (int j = 0; j < D; ++j) {
      v4d* b = reinterpret_cast<v4d*>(B + static_cast<long>(j) * KP);
      const double v = y[j];
      for (int w = 0; w < W; ++w) b[w] += v * aa[w];
    }
  }
}

inline __attribute__((always_inline)) void pass_dynamic(const float* data, int D, int begin, int end,
                                                        const double* U, int kp, double* B,
                                                        const PassFrameFunction& frame) {
  std::vector<double> z(kp), a(kp);
  for (int t = begin; t < end; ++t) {
    const float* y = data + static_cast<long>(t) * D;
    std::fill(z.begin(), z.end(), 0.0);
    for (int j = 0; j < D; ++j) {
      const double* u = U + static_cast<long>(j) * kp;
      const double v = y[j];
      for (int k = 0; k < kp; ++k) z[k] += v * u[k];
    }
    frame(t, z.data(), a.data());
    for (int j = 0; j < D; ++j) {
      double* b = B + static_cast<long>(j) * kp;
      const double v = y[j];
      for (int k = 0; k < kp; ++k) b[k] += v * a[k];
    }
  }
}

#define DH_PASS_BODY                                                                         \
  switch (kp) {                                                                              \
    case 4: return pass_fixed<4>(data, D, begin, end, U, B, frame);                          \
    case 8: return pass_fixed<8>(data, D, begin, end, U, B, frame);                          \
    case 12: return pass_fixed<12>(data, D, begin, end, U, B, frame);                        \
    case 16: return pass_fixed<16>(data, D, begin, end, U, B, frame);                        \
    default: return pass_dynamic(data, D, begin, end, U, kp, B, frame);                      \
  }

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2,fma"))) void pass_avx2(const float* data, int D, int begin, int end,
                                                   const double* U, int kp, double* B,
                                                   const PassFrameFunction& frame) {
  DH_PASS_BODY
}
#endif

void pass_baseline(const float* data, int D, int begin, int end, const double* U, int kp, double* B,
                   const PassFrameFunction& frame) {
  DH_PASS_BODY
}

#undef DH_PASS_BODY

}  // namespace

void accumulate_pass(const float* data, int D, int begin, int end, const double* U, int kp, double* B,
                     const PassFrameFunction& frame) {
  assert(kp % 4 == 0);
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (avx2) return pass_avx2(data, D, begin, end, U, kp, B, frame);
#endif
  pass_baseline(data, D, begin, end, U, kp, B, frame);
}

}  // namespace dh
