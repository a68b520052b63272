// Register-blocked fp32 GEMM: 6 x 16 output tiles, B rows loaded as vectors,
// A entries broadcast; fused bias / residual / ReLU epilogue.
#include <algorithm>

#include "kernels/fast/simd.h"
#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

constexpr int kMr = 6;
constexpr int kNr = 16;

// Lanes past the last column compute on padding and are never stored.
template <int MR>
__attribute__((always_inline)) inline void Tile(int k, const float* a, int lda, const float* b,
                                                int ldb, V16* acc) {
  for (int i = 0; i < MR; ++i) acc[i] = V16{};
  for (int p = 0; p < k; ++p) {
    const V16 bv = LoadV16(b + static_cast<size_t>(p) * ldb);
    for (int i = 0; i < MR; ++i) acc[i] += a[static_cast<size_t>(i) * lda + p] * bv;
  }
}

__attribute__((always_inline)) inline void Store(int mr, int nr, int row0, int col0, int n,
                                                 const V16* acc, const ConvEpilogue& e, float* c) {
  for (int i = 0; i < mr; ++i) {
    const size_t base = static_cast<size_t>(row0 + i) * n + col0;
    V16 v = acc[i];
    if (e.bias) v += e.bias[row0 + i];
    if (e.residual)
      v += nr == kNr ? LoadV16(e.residual + base) : LoadPartialV16(e.residual + base, nr);
    if (e.relu) v = v < 0.f ? V16{} : v;
    if (nr == kNr) {
      StoreV16(c + base, v);
    } else {
      float tmp[kNr];
      StoreV16(tmp, v);
      std::copy(tmp, tmp + nr, c + base);
    }
  }
}

__attribute__((always_inline)) inline void GemmBody(int m, int n, int k, const float* a,
                                                    const float* b, int ldb, const ConvEpilogue& e,
                                                    float* c) {
  V16 acc[kMr];
  for (int j0 = 0; j0 < n; j0 += kNr) {
    const int nr = std::min(kNr, n - j0);
    int i0 = 0;
    for (; i0 + kMr <= m; i0 += kMr) {
      Tile<kMr>(k, a + static_cast<size_t>(i0) * k, k, b + j0, ldb, acc);
      Store(kMr, nr, i0, j0, n, acc, e, c);
    }
    for (; i0 < m; ++i0) {
      Tile<1>(k, a + static_cast<size_t>(i0) * k, k, b + j0, ldb, acc);
      Store(1, nr, i0, j0, n, acc, e, c);
    }
  }
}

}  // namespace

int GemmLdb(int n) { return (n + kNr - 1) / kNr * kNr; }

HYDRA_ISA_DISPATCH(void, Gemm, GemmBody,
                   (int m, int n, int k, const float* a, const float* b, int ldb,
                    const ConvEpilogue& e, float* c),
                   (m, n, k, a, b, ldb, e, c))

}  // namespace hydra::fast
