// One streaming pass over a T × D float data matrix (the aligned markers), the only place the sparse stage
// touches the full data in its iterations. Per frame t it computes
//     z_t = Uᵀ y_t                      (U: D × kp, y_t: row t, missing entries stored as 0)
//     a_t = frame(t, z_t)               (caller's per-frame step, e.g. the E-step's small solve)
//     B  += y_t a_tᵀ                    (B: D × kp)
// so one read of the data serves both halves of an EM iteration (Roweis 1998, "EM algorithms for PCA and
// SPCA": the E-step needs Uᵀy, the M-step needs Σ y αᵀ). Data are float; products and sums are double.
#pragma once

#include <functional>

namespace dh {

// frame(t, z, a): z has kp entries (read), a has kp entries (write every one; pad with 0).
using PassFrameFunction = std::function<void(int frame, const double* z, double* a)>;

// Rows [begin, end) of `data` (row-major, row stride D floats). U and B are row-major D × kp doubles; B is
// accumulated into (not cleared). kp must be a multiple of 4. Uses AVX2/FMA when the CPU has them.
void accumulate_pass(const float* data, int D, int begin, int end, const double* U, int kp, double* B,
                     const PassFrameFunction& frame);

}  // namespace dh
