// Register-blocked fp32 GEMM on panel-major B: 6-row x (16 * NV)-column
// output tiles, B rows loaded as vectors, A entries broadcast, fused bias /
// residual / ReLU epilogue. NV = 2 on AVX-512 (12 zmm accumulators), 1 elsewhere (12 ymm on
// AVX2). Each output element is one dot product in k order whatever the tile
// or row range, so results do not depend on how rows are split.
#include <algorithm>

#include "kernels/fast/simd.h"
#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

constexpr int kMr = 6;
constexpr int kLanes = 16;

// Lanes past the last column compute on padding and are never stored.
template <int MR, int NV>
__attribute__((always_inline)) inline void Tile(int k, const float* a, int lda, const float* b,
                                                V16 (&acc)[kMr][2]) {
  for (int i = 0; i < MR; ++i)
    for (int v = 0; v < NV; ++v) acc[i][v] = V16{};
  for (int p = 0; p < k; ++p) {
    V16 bv[NV];
    for (int v = 0; v < NV; ++v)
      bv[v] = LoadV16(b + static_cast<size_t>(p) * kGemmPanel + v * kLanes);
    for (int i = 0; i < MR; ++i) {
      const float ai = a[static_cast<size_t>(i) * lda + p];
      for (int v = 0; v < NV; ++v) acc[i][v] += ai * bv[v];
    }
  }
}

template <int MR, int NV>
__attribute__((always_inline)) inline void Store(int row0, int col0, int n,
                                                 const V16 (&acc)[kMr][2], const ConvEpilogue& e,
                                                 float* c) {
  for (int i = 0; i < MR; ++i) {
    for (int v = 0; v < NV; ++v) {
      const int col = col0 + v * kLanes;
      const int nr = std::min(kLanes, n - col);
      if (nr <= 0) break;
      const size_t base = static_cast<size_t>(row0 + i) * n + col;
      V16 x = acc[i][v];
      if (e.bias) x += e.bias[row0 + i];
      if (e.residual)
        x += nr == kLanes ? LoadV16(e.residual + base) : LoadPartialV16(e.residual + base, nr);
      if (e.relu) x = x < 0.f ? V16{} : x;
      if (nr == kLanes) {
        StoreV16(c + base, x);
      } else {
        float tmp[kLanes];
        StoreV16(tmp, x);
        std::copy(tmp, tmp + nr, c + base);
      }
    }
  }
}

// One MR-row tile at row i.
template <int MR, int NV>
__attribute__((always_inline)) inline void Rows(int i, int col0, int n, int k, const float* a,
                                                const float* b, const ConvEpilogue& e, float* c,
                                                V16 (&acc)[kMr][2]) {
  Tile<MR, NV>(k, a + static_cast<size_t>(i) * k, k, b, acc);
  Store<MR, NV>(i, col0, n, acc, e, c);
}

// Columns [col0, col0 + 16 * NV) of rows [row0, row1); `b` points at the
// panel (plus 16 for its second half).
template <int NV>
__attribute__((always_inline)) inline void Strip(int row0, int row1, int col0, int n, int k,
                                                 const float* a, const float* b,
                                                 const ConvEpilogue& e, float* c) {
  V16 acc[kMr][2];
  int i = row0;
  for (; i + kMr <= row1; i += kMr) Rows<kMr, NV>(i, col0, n, k, a, b, e, c, acc);
  // The remaining rows as one shorter tile: enough accumulators in flight
  // to keep the FMA pipes busy (a 1-row tile runs at a quarter of the rate).
  switch (row1 - i) {
    case 5:
      return Rows<5, NV>(i, col0, n, k, a, b, e, c, acc);
    case 4:
      return Rows<4, NV>(i, col0, n, k, a, b, e, c, acc);
    case 3:
      return Rows<3, NV>(i, col0, n, k, a, b, e, c, acc);
    case 2:
      return Rows<2, NV>(i, col0, n, k, a, b, e, c, acc);
    case 1:
      return Rows<1, NV>(i, col0, n, k, a, b, e, c, acc);
    default:
      return;
  }
}

template <int NV>
__attribute__((always_inline)) inline void GemmRowsBody(int row0, int row1, int n, int k,
                                                        const float* a, const float* b,
                                                        const ConvEpilogue& e, float* c) {
  for (int p = 0; p < GemmPanels(n); ++p) {
    const float* panel = b + static_cast<size_t>(p) * k * kGemmPanel;
    const int col0 = p * kGemmPanel;
    if (NV == 2 && col0 + kLanes < n) {
      Strip<2>(row0, row1, col0, n, k, a, panel, e, c);
    } else {
      Strip<1>(row0, row1, col0, n, k, a, panel, e, c);
      if (col0 + kLanes < n) Strip<1>(row0, row1, col0 + kLanes, n, k, a, panel + kLanes, e, c);
    }
  }
}

using GemmRowsFn = void (*)(int, int, int, int, const float*, const float*, const ConvEpilogue&,
                            float*);

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f,avx512bw,avx512vl,fma"))) void GemmRowsAvx512(
    int row0, int row1, int n, int k, const float* a, const float* b, const ConvEpilogue& e,
    float* c) {
  GemmRowsBody<2>(row0, row1, n, k, a, b, e, c);
}
__attribute__((target("avx2,fma"))) void GemmRowsAvx2(int row0, int row1, int n, int k,
                                                      const float* a, const float* b,
                                                      const ConvEpilogue& e, float* c) {
  GemmRowsBody<1>(row0, row1, n, k, a, b, e, c);
}
#endif
void GemmRowsBaseline(int row0, int row1, int n, int k, const float* a, const float* b,
                      const ConvEpilogue& e, float* c) {
  GemmRowsBody<1>(row0, row1, n, k, a, b, e, c);
}

GemmRowsFn SelectGemmRows() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (Cpu().avx512) return GemmRowsAvx512;
  if (Cpu().avx2_fma) return GemmRowsAvx2;
#endif
  return GemmRowsBaseline;
}

}  // namespace

void GemmRows(int row0, int row1, int n, int k, const float* a, const float* b_packed,
              const ConvEpilogue& e, float* c) {
  static const GemmRowsFn impl = SelectGemmRows();
  impl(row0, row1, n, k, a, b_packed, e, c);
}

void Gemm(int m, int n, int k, const float* a, const float* b_packed, const ConvEpilogue& e,
          float* c) {
  GemmRows(0, m, n, k, a, b_packed, e, c);
}

}  // namespace hydra::fast
