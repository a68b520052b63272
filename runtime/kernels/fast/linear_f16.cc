// f16-weight GEMV: halves the bytes streamed per tick; AVX-512 widens 16
// halves per instruction (vcvtph2ps), AVX2 8 (F16C, on every AVX2 x86), other
// targets use the portable widening.
#include "kernels/fast/cpu_features.h"
#include "kernels/fast/simd.h"
#include "kernels/half.h"
#include "kernels/kernels.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace hydra::fast {
namespace {

void RowsPortable(int row0, int row1, int k, const uint16_t* w, const float* b, const float* x,
                  float* y) {
  for (int i = row0; i < row1; ++i) {
    const uint16_t* r = w + static_cast<size_t>(i) * k;
    float s = 0.f;
    for (int j = 0; j < k; ++j) s += HalfToFloat(r[j]) * x[j];
    y[i] = s + (b ? b[i] : 0.f);
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f"))) void RowsAvx512(int row0, int row1, int k, const uint16_t* w,
                                                   const float* b, const float* x, float* y) {
  const int k16 = k - k % 16;
  for (int i = row0; i < row1; ++i) {
    const uint16_t* r = w + static_cast<size_t>(i) * k;
    __m512 acc = _mm512_setzero_ps();
    for (int j = 0; j < k16; j += 16) {
      const __m512 wv =
          _mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(r + j)));
      acc = _mm512_fmadd_ps(wv, _mm512_loadu_ps(x + j), acc);
    }
    alignas(64) float lanes[16];
    _mm512_store_ps(lanes, acc);
    float s = 0.f;
    for (float v : lanes) s += v;
    for (int j = k16; j < k; ++j) s += HalfToFloat(r[j]) * x[j];
    y[i] = s + (b ? b[i] : 0.f);
  }
}

__attribute__((target("avx2,fma,f16c"))) void RowsAvx2(int row0, int row1, int k, const uint16_t* w,
                                                       const float* b, const float* x, float* y) {
  const int k8 = k - k % 8;
  for (int i = row0; i < row1; ++i) {
    const uint16_t* r = w + static_cast<size_t>(i) * k;
    __m256 acc = _mm256_setzero_ps();
    for (int j = 0; j < k8; j += 8) {
      const __m256 wv = _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r + j)));
      acc = _mm256_fmadd_ps(wv, _mm256_loadu_ps(x + j), acc);
    }
    alignas(32) float lanes[8];
    _mm256_store_ps(lanes, acc);
    float s = 0.f;
    for (float v : lanes) s += v;
    for (int j = k8; j < k; ++j) s += HalfToFloat(r[j]) * x[j];
    y[i] = s + (b ? b[i] : 0.f);
  }
}
#endif

using RowsFn = void (*)(int, int, int, const uint16_t*, const float*, const float*, float*);

RowsFn Select() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (Cpu().avx512) return RowsAvx512;
  if (Cpu().avx2_fma) return RowsAvx2;
#endif
  return RowsPortable;
}

}  // namespace

void LinearF16Rows(int row0, int row1, int k, const uint16_t* w, const float* b, const float* x,
                   float* y) {
  static const RowsFn impl = Select();
  impl(row0, row1, k, w, b, x, y);
}

}  // namespace hydra::fast
