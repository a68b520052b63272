// uint8 x int8 GEMM with AVX2 (no VNNI): both operands widened to int16 and
// summed in exact pairs by vpmaddwd, 4-row x 16-column tiles, vector epilogue.
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <algorithm>
#include <cstring>

#include "kernels/fast/gemm_u8s8.h"

namespace hydra::fast {
namespace {

constexpr int kMr = 4;
constexpr int kChunk = 256;        // depth quads of weights widened to int16 at a time
constexpr int kNv = kU8Panel / 8;  // 8-column vectors per panel

// Rows [i, i + MR) of a, depth quads [q0, q0 + nq), sign-extended to int16.
template <int MR>
__attribute__((target("avx2,fma"), always_inline)) inline void WidenRows(int i, int q0, int nq,
                                                                         int k, const int8_t* a,
                                                                         int16_t (*w)[kChunk * 4]) {
  for (int r = 0; r < MR; ++r) {
    const int8_t* src = a + static_cast<size_t>(i + r) * k + 4 * q0;
    int q = 0;
    for (; q + 4 <= nq; q += 4)
      _mm256_store_si256(
          reinterpret_cast<__m256i*>(w[r] + 4 * q),
          _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(src + 4 * q))));
    for (; q < nq; ++q)
      for (int t = 0; t < 4; ++t) w[r][4 * q + t] = src[4 * q + t];
  }
}

// acc[r][v0 + v] += row r of w times columns [8 v, 8 v + 8) of b (a panel
// advanced to column 8 v0) over depth quads [0, nq). Out of line: GCC then
// keeps the accumulators in registers.
template <int MR, int NV>
__attribute__((target("avx2,fma"), noinline)) void Accumulate(int nq,
                                                              const int16_t (*w)[kChunk * 4],
                                                              const uint8_t* b, __m256i (*acc)[kNv],
                                                              int v0) {
  // Bytes (t0, t1) and (t2, t3) of each column's depth quad as int16 pairs.
  const __m256i lo_bytes =
      _mm256_setr_epi8(0, -1, 1, -1, 4, -1, 5, -1, 8, -1, 9, -1, 12, -1, 13, -1, 0, -1, 1, -1, 4,
                       -1, 5, -1, 8, -1, 9, -1, 12, -1, 13, -1);
  const __m256i hi_bytes =
      _mm256_setr_epi8(2, -1, 3, -1, 6, -1, 7, -1, 10, -1, 11, -1, 14, -1, 15, -1, 2, -1, 3, -1, 6,
                       -1, 7, -1, 10, -1, 11, -1, 14, -1, 15, -1);
  __m256i s[MR][NV];
  for (int r = 0; r < MR; ++r)
    for (int v = 0; v < NV; ++v) s[r][v] = acc[r][v0 + v];
  for (int q = 0; q < nq; ++q) {
    __m256i lo[NV], hi[NV];
    for (int v = 0; v < NV; ++v) {
      const __m256i bv = _mm256_loadu_si256(
          reinterpret_cast<const __m256i*>(b + (static_cast<size_t>(q) * kU8Panel + 8 * v) * 4));
      lo[v] = _mm256_shuffle_epi8(bv, lo_bytes);
      hi[v] = _mm256_shuffle_epi8(bv, hi_bytes);
    }
    for (int r = 0; r < MR; ++r) {
      int32_t w01, w23;
      std::memcpy(&w01, w[r] + 4 * q, 4);
      std::memcpy(&w23, w[r] + 4 * q + 2, 4);
      const __m256i wlo = _mm256_set1_epi32(w01), whi = _mm256_set1_epi32(w23);
      for (int v = 0; v < NV; ++v) {
        s[r][v] = _mm256_add_epi32(s[r][v], _mm256_madd_epi16(lo[v], wlo));
        s[r][v] = _mm256_add_epi32(s[r][v], _mm256_madd_epi16(hi[v], whi));
      }
    }
  }
  for (int r = 0; r < MR; ++r)
    for (int v = 0; v < NV; ++v) acc[r][v0 + v] = s[r][v];
}

// Rows [i, i + MR) across one panel's `cols` columns (8 per vector), each
// chunk of weights widened once for the whole panel.
template <int MR>
__attribute__((target("avx2,fma"), always_inline)) inline void Avx2Rows(
    int i, int kq, int k, const int8_t* a, const uint8_t* panel, int col, int cols, int n,
    const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  alignas(32) int16_t w[MR][kChunk * 4];
  __m256i acc[MR][kNv];
  for (int r = 0; r < MR; ++r)
    for (int v = 0; v < kNv; ++v) acc[r][v] = _mm256_setzero_si256();
  const int nv = (cols + 7) / 8;
  for (int q0 = 0; q0 < kq; q0 += kChunk) {
    const int nq = std::min(kChunk, kq - q0);
    WidenRows<MR>(i, q0, nq, k, a, w);
    const uint8_t* b = panel + static_cast<size_t>(q0) * kU8Panel * 4;
    for (int v = 0; v + 2 <= nv; v += 2) Accumulate<MR, 2>(nq, w, b + 32 * v, acc, v);
    if (nv % 2) Accumulate<MR, 1>(nq, w, b + 32 * (nv - 1), acc, nv - 1);
  }
  // Epilogue in vector registers: float, scale, bias, residual, ReLU.
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (int r = 0; r < MR; ++r) {
    const int row = i + r;
    const __m256 scale = _mm256_set1_ps(w_scale[row] * x_scale);
    const __m256 bias = _mm256_set1_ps(e.bias ? e.bias[row] : 0.f);
    for (int v = 0; v < nv; ++v) {
      const int left = cols - 8 * v;
      const __m256i mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(left), lane);
      const size_t base = static_cast<size_t>(row) * n + col + 8 * v;
      __m256 x = _mm256_fmadd_ps(_mm256_cvtepi32_ps(acc[r][v]), scale, bias);
      if (e.residual)
        x = _mm256_add_ps(x, left >= 8 ? _mm256_loadu_ps(e.residual + base)
                                       : _mm256_maskload_ps(e.residual + base, mask));
      if (e.relu) x = _mm256_max_ps(x, _mm256_setzero_ps());
      if (left >= 8)
        _mm256_storeu_ps(c + base, x);
      else
        _mm256_maskstore_ps(c + base, mask, x);
    }
  }
}

}  // namespace

__attribute__((target("avx2,fma"))) void GemmU8S8Avx2(int row0, int row1, int panel0, int panel1,
                                                      int n, int k, const int8_t* a,
                                                      const uint8_t* b, const float* w_scale,
                                                      float x_scale, const ConvEpilogue& e,
                                                      float* c) {
  const int kq = k / 4;
  for (int p = panel0; p < panel1; ++p) {
    const uint8_t* panel = b + static_cast<size_t>(p) * kq * kU8Panel * 4;
    const int col = p * kU8Panel, cols = std::min(kU8Panel, n - col);
    int i = row0;
    for (; i + kMr <= row1; i += kMr)
      Avx2Rows<kMr>(i, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
    for (; i < row1; ++i) Avx2Rows<1>(i, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
  }
}

}  // namespace hydra::fast
#endif
