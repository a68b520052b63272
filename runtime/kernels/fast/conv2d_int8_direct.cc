// Direct int8 conv with AVX-512 VNNI on the pixel-major uint8 input (NHWC,
// channels padded to 4, QuantizeToPixelMajor): a tile of R output pixels x
// NB 16-channel blocks keeps R x NB int32 vectors; per quad (4 depth bytes)
// of a kernel row, NB weight vectors (16 channels x the quad, PackConvInt8Quads)
// are loaded once and each pixel's quad is broadcast against them by VPDPBUSD.
// The sums are exact and the epilogue is ref::Conv2dInt8's, stored straight
// into the NHWC output: no im2col, no channel-major product, no transpose.
// Windows and border rows are conv_window.h's, the walk direct_tiles.h's.
#include "kernels/conv2d_int8.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <cstring>

#include "kernels/fast/direct_tiles.h"

#define HYDRA_VNNI_TARGET __attribute__((target("avx512f,avx512bw,avx512vl,avx512vnni")))
#define HYDRA_VNNI HYDRA_VNNI_TARGET __attribute__((always_inline)) inline

namespace hydra::fast {
namespace {

constexpr int kQuadBytes = 4 * kConvBlock;  // one quad's weights for a block
constexpr int kRoundNearest = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;

// The 4 bytes at p in every dword.
HYDRA_VNNI __m512i BroadcastQuad(const uint8_t* p) {
  uint32_t quad;
  std::memcpy(&quad, p, sizeof quad);
  return _mm512_set1_epi32(static_cast<int>(quad));
}

// acc[r][v] += the dot products of quads [0, n) of each pixel's row.
template <int R, int NB>
HYDRA_VNNI void Quads(int n, const int8_t* const (&w)[NB], const uint8_t* const (&x)[R],
                      __m512i (&acc)[R][NB]) {
  for (int j = 0; j < n; ++j) {
    __m512i wv[NB];
    for (int v = 0; v < NB; ++v)
      wv[v] = _mm512_loadu_si512(w[v] + static_cast<size_t>(j) * kQuadBytes);
    for (int r = 0; r < R; ++r) {
      const __m512i xr = BroadcastQuad(x[r] + 4 * j);
      for (int v = 0; v < NB; ++v) acc[r][v] = _mm512_dpbusd_epi32(acc[r][v], xr, wv[v]);
    }
  }
}

// One conv range's operands; `s` counts the padded channels (int8_channels).
struct Int8Conv {
  const ConvShape& s;
  const uint8_t* in;
  const int8_t* weight;
  const float* w_scale;
  float x_scale;
  const ConvEpilogue& e;
  float* out;

  template <int R, int NB>
  HYDRA_VNNI_TARGET void Tile(int p0, int block) const {
    const int k = s.kernel, quads = k * s.in_channels / 4;
    const TileWindows<uint8_t, R> windows(s, in, p0);
    const int8_t* w[NB];
    for (int v = 0; v < NB; ++v)
      w[v] = weight + static_cast<size_t>(block + v) * k * quads * kQuadBytes;
    __m512i acc[R][NB];
    for (int r = 0; r < R; ++r)
      for (int v = 0; v < NB; ++v) acc[r][v] = _mm512_setzero_si512();
    alignas(64) uint8_t buffer[R][kDirectConvMaxRow];
    for (int ky = 0; ky < k; ++ky) {
      const uint8_t* x[R];
      windows.Rows(s, ky, buffer, x);
      const int8_t* wrow[NB];
      for (int v = 0; v < NB; ++v) wrow[v] = w[v] + static_cast<size_t>(ky) * quads * kQuadBytes;
      Quads<R, NB>(quads, wrow, x, acc);
    }
    // float(acc) * (w_scale * x_scale) + bias (0 without one), + residual, ReLU.
    const int oc0 = block * kConvBlock;
    const __m512 zero = _mm512_setzero_ps();
    for (int v = 0; v < NB; ++v) {
      const int oc = oc0 + v * kConvBlock;
      const __m512 scale = _mm512_mul_ps(_mm512_loadu_ps(w_scale + oc), _mm512_set1_ps(x_scale));
      const __m512 bias = e.bias ? _mm512_loadu_ps(e.bias + oc) : zero;
      for (int r = 0; r < R; ++r) {
        const size_t o = static_cast<size_t>(p0 + r) * s.out_channels + oc;
        // The product rounded on its own (as the reference's): the explicit
        // rounding keeps -ffp-contract=fast from fusing it into the add.
        __m512 y = _mm512_add_ps(
            _mm512_mul_round_ps(_mm512_cvtepi32_ps(acc[r][v]), scale, kRoundNearest), bias);
        if (e.residual) y = _mm512_add_ps(y, _mm512_loadu_ps(e.residual + o));
        if (e.relu) y = _mm512_mask_mov_ps(y, _mm512_cmp_ps_mask(y, zero, _CMP_LT_OQ), zero);
        _mm512_storeu_ps(out + o, y);
      }
    }
  }

  template <int R, int NB>
  HYDRA_VNNI_TARGET __attribute__((flatten, noinline)) static void Blocks(const Int8Conv& c, int p0,
                                                                          int p1, int block) {
    TilePixels<Int8Conv, R, NB>(c, p0, p1, block);
  }
};

}  // namespace

HYDRA_VNNI_TARGET void Conv2dInt8DirectRange(const ConvShape& s, const uint8_t* in_q,
                                             const int8_t* weight, const float* w_scale,
                                             float x_scale, const ConvEpilogue& e, int p0, int p1,
                                             int block0, int block1, float* out) {
  ConvShape padded = s;
  padded.in_channels = s.int8_channels();
  WalkTiles(Int8Conv{padded, in_q, weight, w_scale, x_scale, e, out}, p0, p1, block0, block1);
}

}  // namespace hydra::fast
#endif  // x86-64
