// GEMV that streams each weight row once: eight rows per pass, 16-wide
// accumulators, a fixed reduction order (independent of threads or ISA width).
#include "kernels/fast/simd.h"
#include "kernels/linear.h"

namespace hydra::fast {
namespace {

// Rows [i, i + R): each row's dot product in the same order whatever R.
template <int R>
__attribute__((always_inline)) inline void RowBlock(int i, int k, const float* w, const float* b,
                                                    const float* x, float* y) {
  const int k16 = k - k % 16;
  const float* r[R];
  for (int q = 0; q < R; ++q) r[q] = w + static_cast<size_t>(i + q) * k;
  V16 a[R] = {};
  for (int j = 0; j < k16; j += 16) {
    const V16 xv = LoadVec<V16>(x + j);
    for (int q = 0; q < R; ++q) a[q] += LoadVec<V16>(r[q] + j) * xv;
  }
  for (int q = 0; q < R; ++q) {
    float s = SumVec(a[q]);
    for (int j = k16; j < k; ++j) s += r[q][j] * x[j];
    y[i + q] = s + (b ? b[i + q] : 0.f);
  }
}

// Rows [row0, n): eight rows per pass (more weight streams in flight than
// four: ~10% more bandwidth here), then four, then one.
__attribute__((always_inline)) inline void LinearBody(int row0, int n, int k, const float* w,
                                                      const float* b, const float* x, float* y) {
  int i = row0;
  for (; i + 8 <= n; i += 8) RowBlock<8>(i, k, w, b, x, y);
  for (; i + 4 <= n; i += 4) RowBlock<4>(i, k, w, b, x, y);
  for (; i < n; ++i) RowBlock<1>(i, k, w, b, x, y);
}

HYDRA_ISA_VARIANTS(void, Rows, LinearBody,
                   (int row0, int row1, int k, const float* w, const float* b, const float* x,
                    float* y),
                   (row0, row1, k, w, b, x, y))

}  // namespace

}  // namespace hydra::fast

namespace hydra {

void InitLinear(CpuLevel level, KernelTable* t) {
  t->linear_f32 = fast::RowsFor(level);
  t->linear_isa = fast::IsaVariantName(level);
}

}  // namespace hydra
