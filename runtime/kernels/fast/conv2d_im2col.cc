// Convolution as im2col into arena scratch + the fast GEMM. The im2col matrix
// is written panel-major (GemmPackedB layout) so the GEMM streams it
// sequentially. Each row is first built in a row buffer at the scratch end;
// for short image rows (where per-row copies cost more than the data),
// AVX-512 instead gathers each panel row straight from the input, masked by
// the padding.
#include <algorithm>
#include <climits>
#include <cstring>

#include "kernels/fast/cpu_features.h"
#include "kernels/kernels.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace hydra::fast {
namespace {

// Output rows at most this wide are gathered (AVX-512).
constexpr int kGatherMaxWidth = 8;

// dst[x] = src[stride * x] for x < count: the inside part of an im2col row.
void CopyStridedPortable(const float* src, int count, int stride, float* dst) {
  for (int x = 0; x < count; ++x) dst[x] = src[stride * x];
}

#if defined(__x86_64__) && defined(__GNUC__)
// Stride 2: 32 floats loaded (masked at the row end), the even ones kept.
__attribute__((target("avx512f"))) void CopyStridedAvx512(const float* src, int count, int stride,
                                                          float* dst) {
  auto mask = [](int lanes) {
    return static_cast<__mmask16>(lanes >= 16 ? 0xFFFF : lanes <= 0 ? 0 : (1u << lanes) - 1);
  };
  if (stride == 1) {
    std::memcpy(dst, src, sizeof(float) * count);
    return;
  }
  if (stride > 2) return CopyStridedPortable(src, count, stride, dst);
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  for (int x = 0; x < count; x += 16) {
    const int left = std::min(16, count - x);
    const int reads = 2 * left - 1;  // the last output reads src[2 * (left - 1)]
    const __m512 v =
        _mm512_permutex2var_ps(_mm512_maskz_loadu_ps(mask(reads), src + 2 * x), even,
                               _mm512_maskz_loadu_ps(mask(reads - 16), src + 2 * x + 16));
    _mm512_mask_storeu_ps(dst + x, mask(left), v);
  }
}
#endif

void CopyStrided(const float* src, int count, int stride, float* dst) {
#if defined(__x86_64__) && defined(__GNUC__)
  static void (*const impl)(const float*, int, int, float*) =
      Cpu().avx512 ? CopyStridedAvx512 : CopyStridedPortable;
#else
  static void (*const impl)(const float*, int, int, float*) = CopyStridedPortable;
#endif
  impl(src, count, stride, dst);
}

// The output positions of one image read from input plane `plane` under
// kernel offset (ky, kx); positions over the padding get 0.
void BuildIm2colRow(const ConvShape& s, const float* plane, int ky, int kx, float* row) {
  const int oh = s.out_height(), ow = s.out_width();
  // x range whose input column lies inside the image
  const int first = kx - s.pad;  // input column of x = 0
  int x0 = first >= 0 ? 0 : (-first + s.stride - 1) / s.stride;
  int x1 = (s.in_width - 1 - first) >= 0 ? (s.in_width - 1 - first) / s.stride + 1 : 0;
  x0 = std::min(x0, ow);
  x1 = std::clamp(x1, x0, ow);
  for (int y = 0; y < oh; ++y) {
    float* dst = row + static_cast<size_t>(y) * ow;
    const int iy = y * s.stride - s.pad + ky;
    if (iy < 0 || iy >= s.in_height) {
      std::fill(dst, dst + ow, 0.f);
      continue;
    }
    const float* src = plane + static_cast<size_t>(iy) * s.in_width + first;
    std::fill(dst, dst + x0, 0.f);
    CopyStrided(src + x0 * s.stride, x1 - x0, s.stride, dst + x0);
    std::fill(dst + x1, dst + ow, 0.f);
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// Column j of the im2col matrix under tap (ky, kx) reads input offset
// base_j + ci * channel + ky * W + kx when its window origin (y0_j + ky,
// x0_j + kx) is inside the image.
__attribute__((target("avx512f"))) void GatherIm2colRowsAvx512(const ConvShape& s, const float* in,
                                                               int row0, int row1, float* scratch) {
  const int n = s.out_columns(), k = s.kernel, depth = s.patch();
  const int oh = s.out_height(), ow = s.out_width();
  const int channel = s.batch * s.in_height * s.in_width;
  const __m512i height = _mm512_set1_epi32(s.in_height), width = _mm512_set1_epi32(s.in_width);
  for (int p = 0; p < GemmPanels(n); ++p) {
    alignas(64) int32_t base[kGemmPanel], y0[kGemmPanel], x0[kGemmPanel];
    for (int c = 0; c < kGemmPanel; ++c) {
      const int j = p * kGemmPanel + c;
      if (j >= n) {  // padding column: never inside, gathers nothing
        base[c] = 0;
        y0[c] = INT_MIN / 2;
        x0[c] = 0;
        continue;
      }
      const int b = j / (oh * ow), y = j / ow % oh, x = j % ow;
      y0[c] = y * s.stride - s.pad;
      x0[c] = x * s.stride - s.pad;
      base[c] = (b * s.in_height + y0[c]) * s.in_width + x0[c];
    }
    float* panel = scratch + static_cast<size_t>(p) * depth * kGemmPanel;
    for (int kk = row0; kk < row1; ++kk) {
      const int ci = kk / (k * k), ky = kk / k % k, kx = kk % k;
      const __m512i offset = _mm512_set1_epi32(ci * channel + ky * s.in_width + kx);
      for (int v = 0; v < 2; ++v) {
        const __m512i iy = _mm512_add_epi32(_mm512_load_si512(y0 + 16 * v), _mm512_set1_epi32(ky));
        const __m512i ix = _mm512_add_epi32(_mm512_load_si512(x0 + 16 * v), _mm512_set1_epi32(kx));
        // Unsigned compares: negative coordinates wrap above the bound.
        const __mmask16 inside =
            _mm512_cmplt_epu32_mask(iy, height) & _mm512_cmplt_epu32_mask(ix, width);
        const __m512i idx = _mm512_add_epi32(_mm512_load_si512(base + 16 * v), offset);
        const __m512 g = _mm512_mask_i32gather_ps(_mm512_setzero_ps(), inside, idx, in, 4);
        _mm512_storeu_ps(panel + static_cast<size_t>(kk) * kGemmPanel + 16 * v, g);
      }
    }
  }
}
#endif

}  // namespace

size_t ConvScratchFloats(const ConvShape& s, int workers) {
  const int n = s.out_columns();
  return static_cast<size_t>(s.patch()) * GemmPanels(n) * kGemmPanel +
         static_cast<size_t>(workers) * n;
}

void Im2colRows(const ConvShape& s, const float* in, int row0, int row1, float* scratch,
                float* row_buffer) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (Cpu().avx512 && s.out_width() <= kGatherMaxWidth)
    return GatherIm2colRowsAvx512(s, in, row0, row1, scratch);
#endif
  const int n = s.out_columns(), k = s.kernel, depth = s.patch();
  const int panels = GemmPanels(n);
  const size_t in_plane = static_cast<size_t>(s.in_height) * s.in_width;
  const size_t out_plane = static_cast<size_t>(s.out_height()) * s.out_width();
  for (int kk = row0; kk < row1; ++kk) {
    const int ci = kk / (k * k), ky = kk / k % k, kx = kk % k;
    for (int b = 0; b < s.batch; ++b)
      BuildIm2colRow(s, in + (static_cast<size_t>(ci) * s.batch + b) * in_plane, ky, kx,
                     row_buffer + b * out_plane);
    for (int p = 0; p < panels; ++p) {
      float* dst = scratch + (static_cast<size_t>(p) * depth + kk) * kGemmPanel;
      const float* src = row_buffer + p * kGemmPanel;
      const int cols = n - p * kGemmPanel;
      if (cols >= kGemmPanel)  // a fixed size: inlined vector moves
        std::memcpy(dst, src, sizeof(float) * kGemmPanel);
      else
        std::memcpy(dst, src, sizeof(float) * cols);
    }
  }
}

void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* scratch, float* out) {
  const int n = s.out_columns();
  float* row = scratch + static_cast<size_t>(s.patch()) * GemmPanels(n) * kGemmPanel;
  Im2colRows(s, in, 0, s.patch(), scratch, row);
  Gemm(s.out_channels, n, s.patch(), weight, scratch, e, out);
}

}  // namespace hydra::fast
