// f16-weight GEMV: halves the bytes streamed per tick; AVX-512 and AVX2
// (F16C) widen 16 / 8 halves per instruction (vcvtph2ps), other targets use
// the portable widening.
#include "kernels/fast/simd.h"
#include "kernels/half.h"
#include "kernels/kernel_table.h"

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
  const int k16 = k - k % 16;
  for (int i = row0; i < row1; ++i) {
    const uint16_t* r = w + static_cast<size_t>(i) * k;
    __m256 acc0 = _mm256_setzero_ps(), acc1 = _mm256_setzero_ps();
    for (int j = 0; j < k16; j += 16) {
      const __m256i h = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(r + j));
      acc0 =
          _mm256_fmadd_ps(_mm256_cvtph_ps(_mm256_castsi256_si128(h)), _mm256_loadu_ps(x + j), acc0);
      acc1 = _mm256_fmadd_ps(_mm256_cvtph_ps(_mm256_extracti128_si256(h, 1)),
                             _mm256_loadu_ps(x + j + 8), acc1);
    }
    alignas(32) float lanes[8];
    _mm256_store_ps(lanes, _mm256_add_ps(acc0, acc1));
    float s = 0.f;
    for (float v : lanes) s += v;
    for (int j = k16; j < k; ++j) s += HalfToFloat(r[j]) * x[j];
    y[i] = s + (b ? b[i] : 0.f);
  }
}
#endif

}  // namespace
}  // namespace hydra::fast

namespace hydra {

void InitLinearF16(CpuLevel level, KernelTable* t) {
  t->linear_f16 = fast::RowsPortable;
#if defined(__x86_64__) && defined(__GNUC__)
  if (HasAvx512(level))
    t->linear_f16 = fast::RowsAvx512;
  else if (HasAvx2(level))
    t->linear_f16 = fast::RowsAvx2;
#endif
  t->linear_f16_isa = fast::IsaVariantName(level);
}

}  // namespace hydra
