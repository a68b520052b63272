// GEMV that streams each weight row once: four rows per pass, 16-wide
// accumulators, a fixed reduction order (independent of threads or ISA width).
#include "kernels/fast/simd.h"
#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

// Rows [row0, n).
__attribute__((always_inline)) inline void LinearBody(int row0, int n, int k, const float* w,
                                                      const float* b, const float* x, float* y) {
  const int k16 = k - k % 16;
  int i = row0;
  for (; i + 4 <= n; i += 4) {
    const float* r0 = w + static_cast<size_t>(i) * k;
    const float* r1 = r0 + k;
    const float* r2 = r1 + k;
    const float* r3 = r2 + k;
    V16 a0 = {}, a1 = {}, a2 = {}, a3 = {};
    for (int j = 0; j < k16; j += 16) {
      const V16 xv = LoadVec<V16>(x + j);
      a0 += LoadVec<V16>(r0 + j) * xv;
      a1 += LoadVec<V16>(r1 + j) * xv;
      a2 += LoadVec<V16>(r2 + j) * xv;
      a3 += LoadVec<V16>(r3 + j) * xv;
    }
    float s0 = SumVec(a0), s1 = SumVec(a1), s2 = SumVec(a2), s3 = SumVec(a3);
    for (int j = k16; j < k; ++j) {
      s0 += r0[j] * x[j];
      s1 += r1[j] * x[j];
      s2 += r2[j] * x[j];
      s3 += r3[j] * x[j];
    }
    y[i] = s0 + (b ? b[i] : 0.f);
    y[i + 1] = s1 + (b ? b[i + 1] : 0.f);
    y[i + 2] = s2 + (b ? b[i + 2] : 0.f);
    y[i + 3] = s3 + (b ? b[i + 3] : 0.f);
  }
  for (; i < n; ++i) {
    const float* r = w + static_cast<size_t>(i) * k;
    V16 a = {};
    for (int j = 0; j < k16; j += 16) a += LoadVec<V16>(r + j) * LoadVec<V16>(x + j);
    float s = SumVec(a);
    for (int j = k16; j < k; ++j) s += r[j] * x[j];
    y[i] = s + (b ? b[i] : 0.f);
  }
}

}  // namespace

HYDRA_ISA_DISPATCH(void, LinearRows, LinearBody,
                   (int row0, int row1, int k, const float* w, const float* b, const float* x,
                    float* y),
                   (row0, row1, k, w, b, x, y))

void Linear(int n, int k, const float* w, const float* b, const float* x, float* y) {
  LinearRows(0, n, k, w, b, x, y);
}

}  // namespace hydra::fast
