// Register-blocked fp32 GEMM on panel-major B: MR-row x (NV vectors)-column
// output tiles, B rows loaded as vectors, A entries broadcast, fused bias /
// residual / ReLU epilogue. Each variant uses the machine's own vector width
// (GCC lowers wider vectors through memory): AVX-512 6 x 2 zmm, AVX2 6 x 2
// ymm (12 accumulators each), aarch64 5 x 4 q (20 of the 32 registers), x86
// baseline 4 x 2 xmm. Each output element is one dot product in k order
// whatever the tile or row range, so results do not depend on how rows are
// split.
#include <algorithm>

#include "kernels/fast/simd.h"
#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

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

// The matrix's last T columns (T <= 2, col..col+T of the panel at `b`) as
// dot products along k, four rows at a time, in full vectors however few the
// columns; each column copied out of the panel first.
constexpr int kTailColumns = 2;
constexpr int kTailMaxDepth = 9 * 512;  // the deepest ResNet-18 conv

template <typename V, int R, int T>
__attribute__((always_inline)) inline void TailRows(int i, int col, int n, int k, const float* a,
                                                    const float (&column)[T][kTailMaxDepth],
                                                    const ConvEpilogue& e, float* c) {
  constexpr int kL = kLanes<V>;
  const int kv = k - k % kL;
  V acc[R][T] = {};
  for (int d = 0; d < kv; d += kL) {
    V cv[T];
    for (int t = 0; t < T; ++t) cv[t] = LoadVec<V>(column[t] + d);
    for (int r = 0; r < R; ++r) {
      const V av = LoadVec<V>(a + static_cast<size_t>(i + r) * k + d);
      for (int t = 0; t < T; ++t) acc[r][t] += av * cv[t];
    }
  }
  for (int r = 0; r < R; ++r)
    for (int t = 0; t < T; ++t) {
      float s = SumVec(acc[r][t]);
      for (int d = kv; d < k; ++d) s += a[static_cast<size_t>(i + r) * k + d] * column[t][d];
      const size_t at = static_cast<size_t>(i + r) * n + col + t;
      if (e.bias) s += e.bias[i + r];
      if (e.residual) s += e.residual[at];
      c[at] = (e.relu && s < 0.f) ? 0.f : s;
    }
}

template <typename V, int T>
__attribute__((always_inline)) inline void TailColumns(int row0, int row1, int col, int n, int k,
                                                       const float* a, const float* b,
                                                       const ConvEpilogue& e, float* c) {
  alignas(64) float column[T][kTailMaxDepth];
  for (int t = 0; t < T; ++t)
    for (int d = 0; d < k; ++d) column[t][d] = b[static_cast<size_t>(d) * kGemmPanel + t];
  int i = row0;
  for (; i + 4 <= row1; i += 4) TailRows<V, 4, T>(i, col, n, k, a, column, e, c);
  for (; i < row1; ++i) TailRows<V, 1, T>(i, col, n, k, a, column, e, c);
}

// Strips of NV vectors across the panels (NV * lanes divides the panel
// width); a last strip that fits one vector computes only that one, and a
// last strip of one vector + 1 or 2 columns (layer4 at 84x84: 18 columns)
// computes those columns as dot products.
template <typename V, int MR_MAX, int NV>
__attribute__((always_inline)) inline void GemmBody(int row0, int row1, int panel0, int panel1,
                                                    int n, int k, const float* a, const float* b,
                                                    const ConvEpilogue& e, float* c) {
  static_assert(kGemmPanel % (NV * kLanes<V>) == 0, "strips must not straddle panels");
  const int end = std::min(n, panel1 * kGemmPanel);
  for (int col = panel0 * kGemmPanel; col < end; col += NV * kLanes<V>) {
    const float* strip =
        b + static_cast<size_t>(col / kGemmPanel) * k * kGemmPanel + col % kGemmPanel;
    const int tail = n - col - kLanes<V>;
    if (NV > 1 && tail > 0 && tail <= kTailColumns && k <= kTailMaxDepth) {
      Strip<V, MR_MAX, 1>(row0, row1, col, n, k, a, strip, e, c);
      if (tail == 1)
        TailColumns<V, 1>(row0, row1, col + kLanes<V>, n, k, a, strip + kLanes<V>, e, c);
      else
        TailColumns<V, 2>(row0, row1, col + kLanes<V>, n, k, a, strip + kLanes<V>, e, c);
    } else if (n - col <= kLanes<V>) {
      Strip<V, MR_MAX, 1>(row0, row1, col, n, k, a, strip, e, c);
    } else {
      Strip<V, MR_MAX, NV>(row0, row1, col, n, k, a, strip, e, c);
    }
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
