// int8 convolution: uint8 activations x int8 weights -> int32, VNNI layout.
// AVX-512 VNNI (vpdpbusd) when the CPU has it, portable loops otherwise.
#include <algorithm>
#include <cstring>

#include "kernels/kernels.h"
#include "kernels/quantize.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace hydra::fast {
namespace {

constexpr int kPanel = 32;
constexpr int kMr = 6;

size_t PackedBytes(const ConvShape& s) {
  return static_cast<size_t>(s.patch()) * GemmPanels(s.out_columns()) * kPanel;
}

// Float epilogue of one output row segment.
inline void Finish(int row, int col, int cols, int n, const int32_t* acc, const float* w_scale,
                   float x_scale, const ConvEpilogue& e, float* c) {
  const float scale = w_scale[row] * x_scale;
  const float bias = e.bias ? e.bias[row] : 0.f;
  const size_t base = static_cast<size_t>(row) * n + col;
  for (int j = 0; j < cols; ++j) {
    float v = static_cast<float>(acc[j]) * scale + bias;
    if (e.residual) v += e.residual[base + j];
    c[base + j] = (e.relu && v < 0.f) ? 0.f : v;
  }
}

void GemmRowsPortable(int row0, int row1, int n, int k, const int8_t* a, const uint8_t* b,
                      const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  const int kq = k / 4;
  for (int p = 0; p < GemmPanels(n); ++p) {
    const uint8_t* panel = b + static_cast<size_t>(p) * kq * kPanel * 4;
    const int cols = std::min(kPanel, n - p * kPanel);
    for (int i = row0; i < row1; ++i) {
      int32_t acc[kPanel] = {};
      const int8_t* ar = a + static_cast<size_t>(i) * k;
      for (int q = 0; q < kq; ++q) {
        const uint8_t* bq = panel + static_cast<size_t>(q) * kPanel * 4;
        for (int j = 0; j < kPanel; ++j)
          for (int t = 0; t < 4; ++t) acc[j] += int32_t{bq[j * 4 + t]} * ar[4 * q + t];
      }
      Finish(i, p * kPanel, cols, n, acc, w_scale, x_scale, e, c);
    }
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
template <int MR, int NV>
__attribute__((target("avx512f,avx512bw,avx512vnni"), always_inline)) inline void VnniTile(
    int i, int kq, int k, const int8_t* a, const uint8_t* panel, int col, int cols, int n,
    const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  __m512i acc[MR][NV];
  for (int r = 0; r < MR; ++r)
    for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_setzero_si512();
  for (int q = 0; q < kq; ++q) {
    __m512i bv[NV];
    for (int v = 0; v < NV; ++v)
      bv[v] = _mm512_loadu_si512(panel + (static_cast<size_t>(q) * kPanel + 16 * v) * 4);
    for (int r = 0; r < MR; ++r) {
      int32_t a4;
      std::memcpy(&a4, a + static_cast<size_t>(i + r) * k + 4 * q, 4);
      const __m512i av = _mm512_set1_epi32(a4);
      for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_dpbusd_epi32(acc[r][v], bv[v], av);
    }
  }
  // Epilogue in vector registers: float, scale, bias, residual, ReLU.
  for (int r = 0; r < MR; ++r) {
    const int row = i + r;
    const __m512 scale = _mm512_set1_ps(w_scale[row] * x_scale);
    const __m512 bias = _mm512_set1_ps(e.bias ? e.bias[row] : 0.f);
    for (int v = 0; v < NV; ++v) {
      const int left = cols - 16 * v;
      if (left <= 0) break;
      const __mmask16 mask = left >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << left) - 1);
      const size_t base = static_cast<size_t>(row) * n + col + 16 * v;
      __m512 x = _mm512_fmadd_ps(_mm512_cvtepi32_ps(acc[r][v]), scale, bias);
      if (e.residual) x = _mm512_add_ps(x, _mm512_maskz_loadu_ps(mask, e.residual + base));
      if (e.relu) x = _mm512_max_ps(x, _mm512_setzero_ps());
      _mm512_mask_storeu_ps(c + base, mask, x);
    }
  }
}

template <int NV>
__attribute__((target("avx512f,avx512bw,avx512vnni"), always_inline)) inline void VnniPanel(
    int row0, int row1, int kq, int k, const int8_t* a, const uint8_t* panel, int col, int cols,
    int n, const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  int i = row0;
  for (; i + kMr <= row1; i += kMr)
    VnniTile<kMr, NV>(i, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
  for (; i < row1; ++i) VnniTile<1, NV>(i, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
}

__attribute__((target("avx512f,avx512bw,avx512vnni"))) void GemmRowsVnni(
    int row0, int row1, int n, int k, const int8_t* a, const uint8_t* b, const float* w_scale,
    float x_scale, const ConvEpilogue& e, float* c) {
  const int kq = k / 4;
  for (int p = 0; p < GemmPanels(n); ++p) {
    const uint8_t* panel = b + static_cast<size_t>(p) * kq * kPanel * 4;
    const int col = p * kPanel, cols = std::min(kPanel, n - col);
    if (cols > 16)
      VnniPanel<2>(row0, row1, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
    else
      VnniPanel<1>(row0, row1, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
  }
}
#endif

using GemmFn = void (*)(int, int, int, int, const int8_t*, const uint8_t*, const float*, float,
                        const ConvEpilogue&, float*);

GemmFn SelectGemm() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx512vnni") && __builtin_cpu_supports("avx512bw"))
    return GemmRowsVnni;
#endif
  return GemmRowsPortable;
}

}  // namespace

size_t ConvInt8ScratchBytes(const ConvShape& s) {
  const size_t input = static_cast<size_t>(s.in_channels) * s.batch * s.in_height * s.in_width;
  return input + PackedBytes(s);
}

void QuantizeToPixelMajor(const ConvShape& s, const float* in, float x_scale, size_t p0, size_t p1,
                          uint8_t* in_q) {
  const size_t pixels = static_cast<size_t>(s.batch) * s.in_height * s.in_width;
  const float inv = 1.f / x_scale;
  constexpr int kBlock = 16;  // channels per pass: 16 read streams, 16-byte writes
  for (int cb = 0; cb < s.in_channels; cb += kBlock) {
    const int ce = std::min(cb + kBlock, s.in_channels);
    for (size_t i = p0; i < p1; ++i)
      for (int c = cb; c < ce; ++c)  // channel c of every image: [batch][H][W]
        in_q[i * s.in_channels + c] = static_cast<uint8_t>(
            static_cast<int>(std::clamp(in[c * pixels + i] * inv, 0.f, 255.f) + 0.5f));
  }
}

void Im2colU8Columns(const ConvShape& s, const uint8_t* in_q, int j0, int j1, uint8_t* packed) {
  const int oh = s.out_height(), ow = s.out_width(), k = s.kernel, c4 = s.in_channels / 4;
  const int kq = k * k * c4;
  for (int j = j0; j < j1; ++j) {
    const int b = j / (oh * ow), y = j / ow % oh, x = j % ow;
    uint8_t* dst = packed + (static_cast<size_t>(j / kPanel) * kq * kPanel + j % kPanel) * 4;
    for (int ky = 0; ky < k; ++ky) {
      const int iy = y * s.stride - s.pad + ky;
      for (int kx = 0; kx < k; ++kx) {
        const int ix = x * s.stride - s.pad + kx;
        uint8_t* d = dst + static_cast<size_t>((ky * k + kx) * c4) * kPanel * 4;
        if (iy < 0 || iy >= s.in_height || ix < 0 || ix >= s.in_width) {
          for (int q = 0; q < c4; ++q) std::memset(d + q * kPanel * 4, 0, 4);
          continue;
        }
        const uint8_t* src =
            in_q + ((static_cast<size_t>(b) * s.in_height + iy) * s.in_width + ix) * s.in_channels;
        for (int q = 0; q < c4; ++q) std::memcpy(d + q * kPanel * 4, src + 4 * q, 4);
      }
    }
  }
}

void GemmU8S8Rows(int row0, int row1, int n, int k, const int8_t* a, const uint8_t* b_packed,
                  const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  static const GemmFn impl = SelectGemm();
  impl(row0, row1, n, k, a, b_packed, w_scale, x_scale, e, c);
}

void Conv2dInt8(const ConvShape& s, const float* in, const int8_t* weight, const float* w_scale,
                const ConvEpilogue& e, uint8_t* scratch, float* out) {
  const size_t input = static_cast<size_t>(s.in_channels) * s.batch * s.in_height * s.in_width;
  uint8_t* in_q = scratch;
  uint8_t* packed = scratch + input;
  const float x_scale = U8Scale(input, in);
  QuantizeToPixelMajor(s, in, x_scale, 0, static_cast<size_t>(s.batch) * s.in_height * s.in_width,
                       in_q);
  Im2colU8Columns(s, in_q, 0, s.out_columns(), packed);
  GemmU8S8Rows(0, s.out_channels, s.out_columns(), s.patch(), weight, packed, w_scale, x_scale, e,
               out);
}

}  // namespace hydra::fast
