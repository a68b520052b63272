// The kernel table's im2col_u8: pixel-major uint8 input -> VNNI-ordered panels.
// With AVX-512, 16 columns at a time: each column's 4-byte channel groups are
// one row of a 16x16 dword matrix, transposed in registers into 16 panel
// rows. Plain loops elsewhere and for unaligned head / tail columns.
#include <algorithm>
#include <cstring>

#include "kernels/fast/gemm_u8s8.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace hydra::fast {
namespace {

struct Geometry {
  int oh, ow, k, c4, kq;
  explicit Geometry(const ConvShape& s)
      : oh(s.out_height()),
        ow(s.out_width()),
        k(s.kernel),
        c4(s.int8_channels() / 4),
        kq(k * k * c4) {}
  // Where column j's window starts: image, top row, left column.
  struct Window {
    int b, y0, x0;
  };
  Window WindowOf(const ConvShape& s, int j) const {
    return {j / (oh * ow), j / ow % oh * s.stride - s.pad, j % ow * s.stride - s.pad};
  }
  // The input pixel under tap (ky, kx) of a window, or nullptr in the padding.
  static const uint8_t* Source(const ConvShape& s, const uint8_t* in_q, Window w, int ky, int kx) {
    const int iy = w.y0 + ky, ix = w.x0 + kx;
    if (iy < 0 || iy >= s.in_height || ix < 0 || ix >= s.in_width) return nullptr;
    return in_q +
           ((static_cast<size_t>(w.b) * s.in_height + iy) * s.in_width + ix) * s.int8_channels();
  }
  // Panel row of depth quad 0 of tap (ky, kx) at column j.
  uint8_t* Dest(uint8_t* packed, int j, int ky, int kx) const {
    return packed + (static_cast<size_t>(j / kU8Panel) * kq * kU8Panel + j % kU8Panel) * 4 +
           static_cast<size_t>((ky * k + kx) * c4) * kU8Panel * 4;
  }
};

void ColumnsPortable(const ConvShape& s, const Geometry& g, const uint8_t* in_q, int j0, int j1,
                     uint8_t* packed) {
  for (int j = j0; j < j1; ++j) {
    const Geometry::Window w = g.WindowOf(s, j);
    for (int ky = 0; ky < g.k; ++ky)
      for (int kx = 0; kx < g.k; ++kx) {
        const uint8_t* src = Geometry::Source(s, in_q, w, ky, kx);
        uint8_t* d = g.Dest(packed, j, ky, kx);
        for (int q = 0; q < g.c4; ++q) {
          if (src)
            std::memcpy(d + q * kU8Panel * 4, src + 4 * q, 4);
          else
            std::memset(d + q * kU8Panel * 4, 0, 4);
        }
      }
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// r[i] lane l  ->  r[l] lane i.
__attribute__((target("avx512f"), always_inline)) inline void Transpose16x16Dwords(__m512i r[16]) {
  __m512i t[16];
  for (int i = 0; i < 8; ++i) {
    t[2 * i] = _mm512_unpacklo_epi32(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = _mm512_unpackhi_epi32(r[2 * i], r[2 * i + 1]);
  }
  for (int g = 0; g < 4; ++g) {
    r[4 * g] = _mm512_unpacklo_epi64(t[4 * g], t[4 * g + 2]);
    r[4 * g + 1] = _mm512_unpackhi_epi64(t[4 * g], t[4 * g + 2]);
    r[4 * g + 2] = _mm512_unpacklo_epi64(t[4 * g + 1], t[4 * g + 3]);
    r[4 * g + 3] = _mm512_unpackhi_epi64(t[4 * g + 1], t[4 * g + 3]);
  }
  for (int h = 0; h < 2; ++h)
    for (int m = 0; m < 4; ++m) {
      t[8 * h + m] = _mm512_shuffle_i32x4(r[8 * h + m], r[8 * h + 4 + m], 0x88);
      t[8 * h + 4 + m] = _mm512_shuffle_i32x4(r[8 * h + m], r[8 * h + 4 + m], 0xdd);
    }
  for (int m = 0; m < 8; ++m) {
    r[m] = _mm512_shuffle_i32x4(t[m], t[8 + m], 0x88);
    r[8 + m] = _mm512_shuffle_i32x4(t[m], t[8 + m], 0xdd);
  }
}

// Columns [j, j + 16), j a multiple of 16.
__attribute__((target("avx512f"))) void Block16Avx512(const ConvShape& s, const Geometry& g,
                                                      const uint8_t* in_q, int j, uint8_t* packed) {
  Geometry::Window w[16];
  for (int c = 0; c < 16; ++c) w[c] = g.WindowOf(s, j + c);
  for (int ky = 0; ky < g.k; ++ky)
    for (int kx = 0; kx < g.k; ++kx) {
      const uint8_t* src[16];
      for (int c = 0; c < 16; ++c) src[c] = Geometry::Source(s, in_q, w[c], ky, kx);
      uint8_t* d = g.Dest(packed, j, ky, kx);
      for (int qb = 0; qb < g.c4; qb += 16) {
        const int nq = std::min(16, g.c4 - qb);
        const __mmask16 mask = static_cast<__mmask16>((1u << nq) - 1);
        __m512i r[16];
        for (int c = 0; c < 16; ++c)
          r[c] = src[c] ? _mm512_maskz_loadu_epi32(mask, src[c] + 4 * qb) : _mm512_setzero_si512();
        Transpose16x16Dwords(r);
        for (int q = 0; q < nq; ++q) _mm512_storeu_si512(d + (qb + q) * kU8Panel * 4, r[q]);
      }
    }
}

// The same when a whole kernel row of taps fits one vector (k * c4 <= 16,
// e.g. the first conv: 7 taps x 1 quad): its depth quads are one contiguous
// run of input pixels, so each column loads the run (expanded past the image
// edge with zeros) and one transpose serves all k taps of the row.
__attribute__((target("avx512f"))) void Block16RowsAvx512(const ConvShape& s, const Geometry& g,
                                                          const uint8_t* in_q, int j,
                                                          uint8_t* packed) {
  Geometry::Window w[16];
  for (int c = 0; c < 16; ++c) w[c] = g.WindowOf(s, j + c);
  const int run = g.k * g.c4;
  const size_t pixel = static_cast<size_t>(g.c4) * 4;
  for (int ky = 0; ky < g.k; ++ky) {
    __m512i r[16];
    for (int c = 0; c < 16; ++c) {
      const int iy = w[c].y0 + ky;
      const int kx0 = std::max(0, -w[c].x0), kx1 = std::min(g.k, s.in_width - w[c].x0);
      if (iy < 0 || iy >= s.in_height || kx0 >= kx1) {
        r[c] = _mm512_setzero_si512();
        continue;
      }
      const uint8_t* first =
          in_q +
          ((static_cast<size_t>(w[c].b) * s.in_height + iy) * s.in_width + w[c].x0 + kx0) * pixel;
      const int n = (kx1 - kx0) * g.c4;
      const __m512i v = _mm512_maskz_loadu_epi32(static_cast<__mmask16>((1u << n) - 1), first);
      r[c] = _mm512_maskz_expand_epi32(static_cast<__mmask16>(((1u << n) - 1) << (kx0 * g.c4)), v);
    }
    Transpose16x16Dwords(r);
    uint8_t* d = g.Dest(packed, j, ky, 0);
    for (int q = 0; q < run; ++q) _mm512_storeu_si512(d + q * kU8Panel * 4, r[q]);
  }
}
#endif

void Im2colPortable(const ConvShape& s, const uint8_t* in_q, int j0, int j1, uint8_t* packed) {
  ColumnsPortable(s, Geometry(s), in_q, j0, j1, packed);
}

#if defined(__x86_64__) && defined(__GNUC__)
// Whole 16-column blocks in registers, the unaligned head and tail plainly.
void Im2colAvx512(const ConvShape& s, const uint8_t* in_q, int j0, int j1, uint8_t* packed) {
  const Geometry g(s);
  const int a0 = std::min(j1, (j0 + 15) / 16 * 16), a1 = std::max(a0, j1 / 16 * 16);
  ColumnsPortable(s, g, in_q, j0, a0, packed);
  for (int j = a0; j < a1; j += 16) {
    if (g.k * g.c4 <= 16)
      Block16RowsAvx512(s, g, in_q, j, packed);
    else
      Block16Avx512(s, g, in_q, j, packed);
  }
  ColumnsPortable(s, g, in_q, a1, j1, packed);
}
#endif

}  // namespace

Im2colU8Fn Im2colU8For(CpuLevel level) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (HasAvx512(level)) return Im2colAvx512;
#endif
  (void)level;
  return Im2colPortable;
}

}  // namespace hydra::fast
