// Register-blocked fp32 GEMM on panel-major B: MR-row x (NV vectors)-column
// output tiles, B rows loaded as vectors, A entries broadcast, fused bias /
// residual / ReLU epilogue. x86: 6 rows of 16-float vectors, NV = 2 on AVX-512
// (12 zmm accumulators), 1 elsewhere (12 ymm on AVX2). aarch64: 5 rows of
// 4-float vectors, NV = 4. Each output element is one dot product in k order
// whatever the tile or row range, so results do not depend on how rows are split.
#include <algorithm>
#include <cstring>

#include "kernels/fast/simd.h"
#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

#if defined(__aarch64__)
// One q register (GCC lowers 16-float vectors through memory on NEON). A 5 x 16
// tile holds 20 accumulators, 4 B and 5 A registers of the 32; 6 rows would spill.
typedef float Vec __attribute__((vector_size(16)));
constexpr int kMr = 5;
constexpr int kBaselineNv = 4;
#else
using Vec = V16;
constexpr int kMr = 6;
constexpr int kBaselineNv = 1;
#endif
constexpr int kLanes = sizeof(Vec) / sizeof(float);

inline Vec LoadVec(const float* p) {
  Vec v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
// Loads n < kLanes floats, zero-filling the rest.
inline Vec LoadPartialVec(const float* p, int n) {
  Vec v = {};
  std::memcpy(&v, p, sizeof(float) * n);
  return v;
}
inline void StoreVec(float* p, Vec v) { std::memcpy(p, &v, sizeof(v)); }

// Lanes past the last column compute on padding and are never stored.
template <int MR, int NV>
__attribute__((always_inline)) inline void Tile(int k, const float* a, int lda, const float* b,
                                                Vec (&acc)[kMr][NV]) {
  for (int i = 0; i < MR; ++i)
    for (int v = 0; v < NV; ++v) acc[i][v] = Vec{};
  for (int p = 0; p < k; ++p) {
    Vec bv[NV];
    for (int v = 0; v < NV; ++v)
      bv[v] = LoadVec(b + static_cast<size_t>(p) * kGemmPanel + v * kLanes);
    for (int i = 0; i < MR; ++i) {
      const float ai = a[static_cast<size_t>(i) * lda + p];
      for (int v = 0; v < NV; ++v) acc[i][v] += ai * bv[v];
    }
  }
}

template <int MR, int NV>
__attribute__((always_inline)) inline void Store(int row0, int col0, int n,
                                                 const Vec (&acc)[kMr][NV], const ConvEpilogue& e,
                                                 float* c) {
  for (int i = 0; i < MR; ++i) {
    for (int v = 0; v < NV; ++v) {
      const int col = col0 + v * kLanes;
      const int nr = std::min(kLanes, n - col);
      if (nr <= 0) break;
      const size_t base = static_cast<size_t>(row0 + i) * n + col;
      Vec x = acc[i][v];
      if (e.bias) x += e.bias[row0 + i];
      if (e.residual)
        x += nr == kLanes ? LoadVec(e.residual + base) : LoadPartialVec(e.residual + base, nr);
      if (e.relu) x = x < 0.f ? Vec{} : x;
      if (nr == kLanes) {
        StoreVec(c + base, x);
      } else {
        float tmp[kLanes];
        StoreVec(tmp, x);
        std::copy(tmp, tmp + nr, c + base);
      }
    }
  }
}

// One MR-row tile at row i.
template <int MR, int NV>
__attribute__((always_inline)) inline void Rows(int i, int col0, int n, int k, const float* a,
                                                const float* b, const ConvEpilogue& e, float* c,
                                                Vec (&acc)[kMr][NV]) {
  Tile<MR, NV>(k, a + static_cast<size_t>(i) * k, k, b, acc);
  Store<MR, NV>(i, col0, n, acc, e, c);
}

// Columns [col0, col0 + NV * kLanes) of rows [row0, row1); `b` points at
// column col0 of its panel.
template <int NV>
__attribute__((always_inline)) inline void Strip(int row0, int row1, int col0, int n, int k,
                                                 const float* a, const float* b,
                                                 const ConvEpilogue& e, float* c) {
  Vec acc[kMr][NV];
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

// Strips of NV vectors across the panels; a last strip that fits one vector
// computes only that one.
template <int NV>
__attribute__((always_inline)) inline void GemmRowsBody(int row0, int row1, int n, int k,
                                                        const float* a, const float* b,
                                                        const ConvEpilogue& e, float* c) {
  for (int col = 0; col < n; col += NV * kLanes) {
    const float* strip =
        b + static_cast<size_t>(col / kGemmPanel) * k * kGemmPanel + col % kGemmPanel;
    if (n - col <= kLanes)
      Strip<1>(row0, row1, col, n, k, a, strip, e, c);
    else
      Strip<NV>(row0, row1, col, n, k, a, strip, e, c);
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
  GemmRowsBody<kBaselineNv>(row0, row1, n, k, a, b, e, c);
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
