// Register-blocked fp32 GEMM on panel-major B: MR-row x (NV vectors)-column
// output tiles, B rows loaded as vectors, A entries broadcast, fused bias /
// residual / ReLU epilogue. Each variant uses the machine's own vector width
// (GCC lowers wider vectors through memory): AVX-512 6 x 2 zmm, AVX2 6 x 2
// ymm (12 accumulators each), aarch64 5 x 4 q (20 of the 32 registers), x86
// baseline 4 x 2 xmm. Each output element is one dot product in k order
// whatever the tile or row range, so results do not depend on how rows are
// split.
#include <algorithm>
#include <cstring>

#include "kernels/fast/simd.h"
#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

typedef float V4 __attribute__((vector_size(16)));
typedef float V8 __attribute__((vector_size(32)));

template <typename V>
constexpr int kLanes = sizeof(V) / sizeof(float);

template <typename V>
inline V LoadVec(const float* p) {
  V v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
// Loads n < lanes floats, zero-filling the rest.
template <typename V>
inline V LoadPartialVec(const float* p, int n) {
  V v = {};
  std::memcpy(&v, p, sizeof(float) * n);
  return v;
}
template <typename V>
inline void StoreVec(float* p, V v) {
  std::memcpy(p, &v, sizeof(v));
}

// Tile accumulators: room for the full MR_MAX rows, the first MR in use.
template <typename V, int MR_MAX, int NV>
using Acc = V[MR_MAX][NV];

// Lanes past the last column compute on padding and are never stored.
template <typename V, int MR, int MR_MAX, int NV>
__attribute__((always_inline)) inline void Tile(int k, const float* a, int lda, const float* b,
                                                Acc<V, MR_MAX, NV>& acc) {
  for (int i = 0; i < MR; ++i)
    for (int v = 0; v < NV; ++v) acc[i][v] = V{};
  for (int p = 0; p < k; ++p) {
    V bv[NV];
    for (int v = 0; v < NV; ++v)
      bv[v] = LoadVec<V>(b + static_cast<size_t>(p) * kGemmPanel + v * kLanes<V>);
    for (int i = 0; i < MR; ++i) {
      const float ai = a[static_cast<size_t>(i) * lda + p];
      for (int v = 0; v < NV; ++v) acc[i][v] += ai * bv[v];
    }
  }
}

template <typename V, int MR, int MR_MAX, int NV>
__attribute__((always_inline)) inline void Store(int row0, int col0, int n,
                                                 const Acc<V, MR_MAX, NV>& acc,
                                                 const ConvEpilogue& e, float* c) {
  constexpr int kL = kLanes<V>;
  for (int i = 0; i < MR; ++i) {
    for (int v = 0; v < NV; ++v) {
      const int col = col0 + v * kL;
      const int nr = std::min(kL, n - col);
      if (nr <= 0) break;
      const size_t base = static_cast<size_t>(row0 + i) * n + col;
      V x = acc[i][v];
      if (e.bias) x += e.bias[row0 + i];
      if (e.residual)
        x += nr == kL ? LoadVec<V>(e.residual + base) : LoadPartialVec<V>(e.residual + base, nr);
      if (e.relu) x = x < 0.f ? V{} : x;
      if (nr == kL) {
        StoreVec(c + base, x);
      } else {
        float tmp[kL];
        StoreVec(tmp, x);
        std::copy(tmp, tmp + nr, c + base);
      }
    }
  }
}

// One MR-row tile at row i.
template <typename V, int MR, int MR_MAX, int NV>
__attribute__((always_inline)) inline void Rows(int i, int col0, int n, int k, const float* a,
                                                const float* b, const ConvEpilogue& e, float* c,
                                                Acc<V, MR_MAX, NV>& acc) {
  Tile<V, MR, MR_MAX, NV>(k, a + static_cast<size_t>(i) * k, k, b, acc);
  Store<V, MR, MR_MAX, NV>(i, col0, n, acc, e, c);
}

// The `rows` < MR_MAX rows left after the full tiles, as one shorter tile:
// enough accumulators in flight to keep the FMA pipes busy (a 1-row tile
// runs at a fraction of the rate).
template <typename V, int MR, int MR_MAX, int NV>
__attribute__((always_inline)) inline void Remainder(int rows, int i, int col0, int n, int k,
                                                     const float* a, const float* b,
                                                     const ConvEpilogue& e, float* c,
                                                     Acc<V, MR_MAX, NV>& acc) {
  if constexpr (MR > 0) {
    if (rows == MR) return Rows<V, MR, MR_MAX, NV>(i, col0, n, k, a, b, e, c, acc);
    Remainder<V, MR - 1, MR_MAX, NV>(rows, i, col0, n, k, a, b, e, c, acc);
  }
}

// Columns [col0, col0 + NV * lanes) of rows [row0, row1); `b` points at
// column col0 of its panel.
template <typename V, int MR_MAX, int NV>
__attribute__((always_inline)) inline void Strip(int row0, int row1, int col0, int n, int k,
                                                 const float* a, const float* b,
                                                 const ConvEpilogue& e, float* c) {
  Acc<V, MR_MAX, NV> acc;
  int i = row0;
  for (; i + MR_MAX <= row1; i += MR_MAX)
    Rows<V, MR_MAX, MR_MAX, NV>(i, col0, n, k, a, b, e, c, acc);
  Remainder<V, MR_MAX - 1, MR_MAX, NV>(row1 - i, i, col0, n, k, a, b, e, c, acc);
}

// Strips of NV vectors across the panels (NV * lanes divides the panel
// width); a last strip that fits one vector computes only that one.
template <typename V, int MR_MAX, int NV>
__attribute__((always_inline)) inline void GemmBody(int row0, int row1, int panel0, int panel1,
                                                    int n, int k, const float* a, const float* b,
                                                    const ConvEpilogue& e, float* c) {
  static_assert(kGemmPanel % (NV * kLanes<V>) == 0, "strips must not straddle panels");
  const int end = std::min(n, panel1 * kGemmPanel);
  for (int col = panel0 * kGemmPanel; col < end; col += NV * kLanes<V>) {
    const float* strip =
        b + static_cast<size_t>(col / kGemmPanel) * k * kGemmPanel + col % kGemmPanel;
    if (n - col <= kLanes<V>)
      Strip<V, MR_MAX, 1>(row0, row1, col, n, k, a, strip, e, c);
    else
      Strip<V, MR_MAX, NV>(row0, row1, col, n, k, a, strip, e, c);
  }
}

using GemmFn = void (*)(int, int, int, int, int, int, const float*, const float*,
                        const ConvEpilogue&, float*);

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f,avx512bw,avx512vl,fma"))) void GemmAvx512(
    int row0, int row1, int panel0, int panel1, int n, int k, const float* a, const float* b,
    const ConvEpilogue& e, float* c) {
  GemmBody<V16, 6, 2>(row0, row1, panel0, panel1, n, k, a, b, e, c);
}
__attribute__((target("avx2,fma"))) void GemmAvx2(int row0, int row1, int panel0, int panel1, int n,
                                                  int k, const float* a, const float* b,
                                                  const ConvEpilogue& e, float* c) {
  GemmBody<V8, 6, 2>(row0, row1, panel0, panel1, n, k, a, b, e, c);
}
#endif
void GemmBaseline(int row0, int row1, int panel0, int panel1, int n, int k, const float* a,
                  const float* b, const ConvEpilogue& e, float* c) {
#if defined(__aarch64__)
  GemmBody<V4, 5, 4>(row0, row1, panel0, panel1, n, k, a, b, e, c);
#else
  GemmBody<V4, 4, 2>(row0, row1, panel0, panel1, n, k, a, b, e, c);
#endif
}

GemmFn SelectGemm() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (Cpu().avx512) return GemmAvx512;
  if (Cpu().avx2_fma) return GemmAvx2;
#endif
  return GemmBaseline;
}

}  // namespace

void GemmF32Panels(int row0, int row1, int panel0, int panel1, int n, int k, const float* a,
                   const float* b_packed, const ConvEpilogue& e, float* c) {
  static const GemmFn impl = SelectGemm();
  impl(row0, row1, panel0, panel1, n, k, a, b_packed, e, c);
}

void Gemm(int m, int n, int k, const float* a, const float* b_packed, const ConvEpilogue& e,
          float* c) {
  GemmF32Panels(0, m, 0, GemmPanels(n), n, k, a, b_packed, e, c);
}

}  // namespace hydra::fast
