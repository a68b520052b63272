// fast::QuantizeToPixelMajor: channel-major floats -> pixel-major uint8.
// AVX-512 quantizes 16 channels x 16 pixels at a time and transposes the
// bytes in registers; other CPUs run the plain loop. Same rounding in both.
#include <algorithm>
#include <cstring>

#include "kernels/fast/cpu_features.h"
#include "kernels/kernels.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace hydra::fast {
namespace {

inline uint8_t QuantizeOne(float x, float inv) {
  return static_cast<uint8_t>(static_cast<int>(std::clamp(x * inv, 0.f, 255.f) + 0.5f));
}

// Pixels [p0, p1), their padding channels set to 0.
void QuantizePortable(const ConvShape& s, const float* in, float inv, size_t p0, size_t p1,
                      uint8_t* in_q) {
  const size_t pixels = static_cast<size_t>(s.batch) * s.in_height * s.in_width;
  const int c4 = s.int8_channels();
  constexpr int kBlock = 16;  // channels per pass: 16 read streams, 16-byte writes
  for (int cb = 0; cb < s.in_channels; cb += kBlock) {
    const int ce = std::min(cb + kBlock, s.in_channels);
    for (size_t i = p0; i < p1; ++i)
      for (int c = cb; c < ce; ++c)  // channel c of every image: [batch][H][W]
        in_q[i * c4 + c] = QuantizeOne(in[c * pixels + i], inv);
  }
  for (size_t i = p0; c4 > s.in_channels && i < p1; ++i)
    std::fill(in_q + i * c4 + s.in_channels, in_q + (i + 1) * c4, uint8_t{0});
}

#if defined(__x86_64__) && defined(__GNUC__)
// r[c] = 16 pixels of channel c  ->  r[p] = 16 channels of pixel p.
__attribute__((target("avx512f"), always_inline)) inline void Transpose16x16(__m128i r[16]) {
  __m128i t[16], u[16];
  for (int j = 0; j < 8; ++j) {  // channel pairs; pixels 0-7, then 8-15
    t[j] = _mm_unpacklo_epi8(r[2 * j], r[2 * j + 1]);
    t[8 + j] = _mm_unpackhi_epi8(r[2 * j], r[2 * j + 1]);
  }
  for (int h = 0; h < 2; ++h)  // channel quads m of pixel quads 2h, 2h + 1
    for (int m = 0; m < 4; ++m) {
      u[h * 8 + m] = _mm_unpacklo_epi16(t[h * 8 + 2 * m], t[h * 8 + 2 * m + 1]);
      u[h * 8 + 4 + m] = _mm_unpackhi_epi16(t[h * 8 + 2 * m], t[h * 8 + 2 * m + 1]);
    }
  for (int g = 0; g < 4; ++g)  // channel octets n of pixel pairs (4g, 4g+1), (4g+2, 4g+3)
    for (int n = 0; n < 2; ++n) {
      t[g * 4 + n] = _mm_unpacklo_epi32(u[g * 4 + 2 * n], u[g * 4 + 2 * n + 1]);
      t[g * 4 + 2 + n] = _mm_unpackhi_epi32(u[g * 4 + 2 * n], u[g * 4 + 2 * n + 1]);
    }
  for (int g = 0; g < 4; ++g)  // whole pixels
    for (int q = 0; q < 2; ++q) {
      r[4 * g + 2 * q] = _mm_unpacklo_epi64(t[g * 4 + 2 * q], t[g * 4 + 2 * q + 1]);
      r[4 * g + 2 * q + 1] = _mm_unpackhi_epi64(t[g * 4 + 2 * q], t[g * 4 + 2 * q + 1]);
    }
}

__attribute__((target("avx512f"))) void QuantizeAvx512(const ConvShape& s, const float* in,
                                                       float inv, size_t p0, size_t p1,
                                                       uint8_t* in_q) {
  const size_t pixels = static_cast<size_t>(s.batch) * s.in_height * s.in_width;
  const int channels = s.in_channels;
  const __m512 vinv = _mm512_set1_ps(inv), lo = _mm512_setzero_ps(), hi = _mm512_set1_ps(255.f),
               half = _mm512_set1_ps(0.5f);
  const int c4 = s.int8_channels();
  size_t i = p0;
  for (; i + 16 <= p1; i += 16) {
    // Blocks of 16 channels; the last one may be partial (its missing rows
    // are zero, which also fills the padding channels).
    for (int cb = 0; cb < channels; cb += 16) {
      const int rows = std::min(16, channels - cb);
      __m128i r[16];
      for (int c = 0; c < 16; ++c) {
        if (c >= rows) {
          r[c] = _mm_setzero_si128();
          continue;
        }
        __m512 v = _mm512_mul_ps(_mm512_loadu_ps(in + (cb + c) * pixels + i), vinv);
        v = _mm512_add_ps(_mm512_min_ps(_mm512_max_ps(v, lo), hi), half);
        r[c] = _mm512_cvtusepi32_epi8(_mm512_cvttps_epi32(v));
      }
      Transpose16x16(r);
      const int bytes = std::min(16, c4 - cb);
      for (int p = 0; p < 16; ++p) {
        uint8_t* dst = in_q + (i + p) * c4 + cb;
        if (bytes == 16)
          _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), r[p]);
        else
          std::memcpy(dst, &r[p], bytes);
      }
    }
  }
  QuantizePortable(s, in, inv, i, p1, in_q);  // pixel tail
}
#endif

}  // namespace

void QuantizeToPixelMajor(const ConvShape& s, const float* in, float x_scale, size_t p0, size_t p1,
                          uint8_t* in_q) {
  const float inv = 1.f / x_scale;
#if defined(__x86_64__) && defined(__GNUC__)
  if (Cpu().avx512) return QuantizeAvx512(s, in, inv, p0, p1, in_q);
#endif
  QuantizePortable(s, in, inv, p0, p1, in_q);
}

}  // namespace hydra::fast
