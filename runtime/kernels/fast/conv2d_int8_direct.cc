// Direct integer convs on NHWC input: int8 with VPDPBUSD on the pixel-major
// uint8 input (channels padded to 4, QuantizeToPixelMajor; PackConvInt8Quads
// weights), and the int16 conv of the camera's pixels (kernels/conv2d_int16.h)
// with VPMADDWD on value pairs (PackConvRowPairs weights). A tile of R output
// pixels x NB 16-channel blocks keeps its int32 sums in registers; per 32-bit
// group of a kernel row (4 uint8 depth bytes or 2 int16 values), the blocks'
// weight vectors (16 channels x the group) are loaded once and each pixel's
// group is broadcast against them. The sums are exact and the epilogue is the
// references' (ref::Conv2dInt8, ref::Conv2dInt16), stored straight into the
// NHWC output: no im2col, no channel-major product, no transpose. One body,
// several instruction sets, each a Vectors type below: int8 with AVX-512 VNNI
// (a zmm per block, tiles as direct_tiles.h's defaults), AVX-VNNI (two ymm
// per block, 6 x 1 tiles in 16 registers) and AVX2 for 7-bit weights; int16
// with AVX-512 VNNI, AVX-512BW and AVX2.
// Windows and border rows are conv_window.h's, the walk direct_tiles.h's.
#include "kernels/conv2d_int16.h"
#include "kernels/conv2d_int8.h"
#include "kernels/quantize.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include <cstring>

#include "kernels/fast/direct_tiles.h"

#define HYDRA_ZMM_TARGET __attribute__((target("avx512f,avx512bw,avx512vl")))
#define HYDRA_VNNI_TARGET __attribute__((target("avx512f,avx512bw,avx512vl,avx512vnni")))
// Not always_inline: each target's flattened Run inlines them.
#define HYDRA_ZMM HYDRA_ZMM_TARGET inline
// No "fma": the epilogue's product and sum stay two roundings, as the reference's.
#define HYDRA_YMM_TARGET __attribute__((target("avx2")))
#define HYDRA_YMM HYDRA_YMM_TARGET inline
#define HYDRA_AVXVNNI_TARGET __attribute__((target("avx2,avxvnni")))

namespace hydra::fast {
namespace {

constexpr int kGroupBytes = 4 * kConvBlock;  // one 32-bit group's weights for a block

inline int GroupAt(const void* p) {
  int group;
  std::memcpy(&group, p, sizeof group);
  return group;
}

// 16 channels in one zmm.
struct Zmm {
  using In = uint8_t;
  using Weight = int8_t;
  using Int = __m512i;
  using Float = __m512;
  static constexpr int kPerBlock = 1, kLanes = 16;
  static constexpr int kWideTilePixels = fast::kWideTilePixels,
                       kWideTileBlocks = fast::kWideTileBlocks;
  static constexpr int kRoundNearest = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
  HYDRA_ZMM static Int Zero() { return _mm512_setzero_si512(); }
  HYDRA_ZMM static Int Load(const int8_t* p) { return _mm512_loadu_si512(p); }
  HYDRA_ZMM static Int Broadcast(int group) { return _mm512_set1_epi32(group); }
  HYDRA_VNNI_TARGET inline static Int Dot(Int acc, Int x, Int w) {
    return _mm512_dpbusd_epi32(acc, x, w);
  }
  // float(acc) * scale + bias [+ residual], ReLU, into out[0 .. 16).
  HYDRA_ZMM static void Finish(Int acc, const float* scale, const float* bias,
                               const float* residual, bool relu, float* out) {
    // The product rounded on its own: the explicit rounding keeps
    // -ffp-contract=fast from fusing it into the add.
    const Float zero = _mm512_setzero_ps();
    Float y = _mm512_add_ps(
        _mm512_mul_round_ps(_mm512_cvtepi32_ps(acc), _mm512_loadu_ps(scale), kRoundNearest),
        bias ? _mm512_loadu_ps(bias) : zero);
    if (residual) y = _mm512_add_ps(y, _mm512_loadu_ps(residual));
    if (relu) y = _mm512_mask_mov_ps(y, _mm512_cmp_ps_mask(y, zero, _CMP_LT_OQ), zero);
    _mm512_storeu_ps(out, y);
  }
  HYDRA_ZMM static void Scale(const float* w_scale, float x_scale, float* out) {
    _mm512_storeu_ps(out, _mm512_mul_ps(_mm512_loadu_ps(w_scale), _mm512_set1_ps(x_scale)));
  }
};

// 16 channels in two ymm (8 each).
struct Ymm {
  using In = uint8_t;
  using Weight = int8_t;
  using Int = __m256i;
  using Float = __m256;
  static constexpr int kPerBlock = 2, kLanes = 8;
  // 6 pixels x 1 block: 12 accumulators, 2 weight vectors and a broadcast.
  static constexpr int kWideTilePixels = 6, kWideTileBlocks = 1;
  HYDRA_YMM static Int Zero() { return _mm256_setzero_si256(); }
  HYDRA_YMM static Int Load(const int8_t* p) {
    return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
  }
  HYDRA_YMM static Int Broadcast(int group) { return _mm256_set1_epi32(group); }
  HYDRA_AVXVNNI_TARGET inline static Int Dot(Int acc, Int x, Int w) {
    return _mm256_dpbusd_avx_epi32(acc, x, w);
  }
  HYDRA_YMM static void Finish(Int acc, const float* scale, const float* bias,
                               const float* residual, bool relu, float* out) {
    const Float zero = _mm256_setzero_ps();
    Float y = _mm256_add_ps(_mm256_mul_ps(_mm256_cvtepi32_ps(acc), _mm256_loadu_ps(scale)),
                            bias ? _mm256_loadu_ps(bias) : zero);
    if (residual) y = _mm256_add_ps(y, _mm256_loadu_ps(residual));
    if (relu) y = _mm256_blendv_ps(y, zero, _mm256_cmp_ps(y, zero, _CMP_LT_OQ));
    _mm256_storeu_ps(out, y);
  }
  HYDRA_YMM static void Scale(const float* w_scale, float x_scale, float* out) {
    _mm256_storeu_ps(out, _mm256_mul_ps(_mm256_loadu_ps(w_scale), _mm256_set1_ps(x_scale)));
    _mm256_storeu_ps(out + 8, _mm256_mul_ps(_mm256_loadu_ps(w_scale + 8), _mm256_set1_ps(x_scale)));
  }
};

// Ymm with 7-bit weights (|w| <= 63) for AVX2 without VNNI: VPMADDUBSW's
// saturating pair sums cannot saturate (2 * 255 * 63 < 2^15), VPMADDWD by
// ones widens them, so the int32 sums are exact as VPDPBUSD's.
struct Ymm7 : Ymm {
  HYDRA_YMM static Int Dot(Int acc, Int x, Int w) {
    const Int pairs = _mm256_maddubs_epi16(x, w);
    return _mm256_add_epi32(acc, _mm256_madd_epi16(pairs, _mm256_set1_epi16(1)));
  }
};

// int16 pairs (pixel values <= 255 times 16-bit weights): VPMADDWD's pair
// sums are exact (its one overflow needs both factors -32768), and so are
// the int32 sums (kernels/conv2d_int16.h bounds the depth); with AVX-512
// VNNI one VPDPWSSD (the same sums, added without saturation) does both.
struct Zmm16 : Zmm {
  using In = int16_t;
  using Weight = int16_t;
  HYDRA_ZMM static Int Dot(Int acc, Int x, Int w) {
    return _mm512_add_epi32(acc, _mm512_madd_epi16(x, w));
  }
};
struct Zmm16Vnni : Zmm16 {
  HYDRA_VNNI_TARGET inline static Int Dot(Int acc, Int x, Int w) {
    return _mm512_dpwssd_epi32(acc, x, w);
  }
};
struct Ymm16 : Ymm {
  using In = int16_t;
  using Weight = int16_t;
  HYDRA_YMM static Int Dot(Int acc, Int x, Int w) {
    return _mm256_add_epi32(acc, _mm256_madd_epi16(x, w));
  }
};

// One tile of R pixels x NB blocks of the conv `c` (an IntConv), written
// once and compiled into each target below: its vector values must live in a
// function of their instruction set (clang refuses them elsewhere).
#define HYDRA_INT_DIRECT_TILE_BODY                                                            \
  using Vec = typename Conv::Vectors;                                                         \
  using In = typename Vec::In;                                                                \
  constexpr int G = 4 / sizeof(In);       /* values per 32-bit group */                       \
  constexpr int NV = NB * Vec::kPerBlock; /* vectors per pixel */                             \
  const ConvShape& s = c.s;                                                                   \
  const int k = s.kernel, row = k * s.in_channels, groups = (row + G - 1) / G;                \
  const TileWindows<In, R> windows(s, c.in, p0);                                              \
  const int8_t* w[NB];                                                                        \
  for (int b = 0; b < NB; ++b)                                                                \
    w[b] = reinterpret_cast<const int8_t*>(c.weight) +                                        \
           static_cast<size_t>(block + b) * k * groups * kGroupBytes;                         \
  typename Vec::Int acc[R][NV];                                                               \
  for (int r = 0; r < R; ++r)                                                                 \
    for (int v = 0; v < NV; ++v) acc[r][v] = Vec::Zero();                                     \
  /* A row's last group may run past it (int16 rows of odd length): the value */              \
  /* after it meets a zero weight, so it only has to be readable: the next one in */          \
  /* the map (kInt16InputSlack), of the zero row, or this zero after a copy. */               \
  alignas(64) In buffer[R][kDirectConvMaxRow];                                                \
  if (row % G != 0)                                                                           \
    for (int r = 0; r < R; ++r) buffer[r][row] = In{};                                        \
  for (int ky = 0; ky < k; ++ky) {                                                            \
    const In* x[R];                                                                           \
    windows.Rows(s, ky, buffer, x);                                                           \
    const size_t at = static_cast<size_t>(ky) * groups * kGroupBytes;                         \
    for (int j = 0; j < groups; ++j) {                                                        \
      typename Vec::Int wv[NV];                                                               \
      for (int v = 0; v < NV; ++v)                                                            \
        wv[v] = Vec::Load(w[v / Vec::kPerBlock] + at + static_cast<size_t>(j) * kGroupBytes + \
                          (v % Vec::kPerBlock) * 4 * Vec::kLanes);                            \
      for (int r = 0; r < R; ++r) {                                                           \
        const typename Vec::Int xr = Vec::Broadcast(GroupAt(x[r] + G * j));                   \
        for (int v = 0; v < NV; ++v) acc[r][v] = Vec::Dot(acc[r][v], xr, wv[v]);              \
      }                                                                                       \
    }                                                                                         \
  }                                                                                           \
  /* float(acc) * (w_scale * x_scale) + bias (0 without one), + residual, ReLU. */            \
  const ConvEpilogue& e = c.e;                                                                \
  for (int b = 0; b < NB; ++b) {                                                              \
    const int oc = (block + b) * kConvBlock;                                                  \
    alignas(64) float scale[kConvBlock];                                                      \
    Vec::Scale(c.w_scale + oc, c.x_scale, scale);                                             \
    for (int r = 0; r < R; ++r) {                                                             \
      const size_t o = static_cast<size_t>(p0 + r) * s.out_channels + oc;                     \
      for (int h = 0; h < Vec::kPerBlock; ++h) {                                              \
        const int at = h * Vec::kLanes;                                                       \
        Vec::Finish(acc[r][b * Vec::kPerBlock + h], scale + at,                               \
                    e.bias ? e.bias + oc + at : nullptr,                                      \
                    e.residual ? e.residual + o + at : nullptr, e.relu, c.out + o + at);      \
      }                                                                                       \
    }                                                                                         \
  }

// The targets: a tile, and each tile shape's walk as one function of its own
// (flatten inlines the tiles and the Vectors' functions into it).
#define HYDRA_INT_DIRECT_TARGET(Name, TARGET)                                                \
  struct Name {                                                                              \
    template <int R, int NB, typename Conv>                                                  \
    TARGET static void Tile(const Conv& c, int p0, int block) {                              \
      HYDRA_INT_DIRECT_TILE_BODY                                                             \
    }                                                                                        \
    template <int R, int NB, typename Conv>                                                  \
    TARGET __attribute__((flatten, noinline)) static void Run(const Conv& c, int p0, int p1, \
                                                              int block) {                   \
      TilePixels<Conv, R, NB>(c, p0, p1, block);                                             \
    }                                                                                        \
  };
HYDRA_INT_DIRECT_TARGET(Avx512VnniTarget, HYDRA_VNNI_TARGET)
HYDRA_INT_DIRECT_TARGET(AvxVnniTarget, HYDRA_AVXVNNI_TARGET)
HYDRA_INT_DIRECT_TARGET(Avx512Target, HYDRA_ZMM_TARGET)
HYDRA_INT_DIRECT_TARGET(Avx2Target, HYDRA_YMM_TARGET)
#undef HYDRA_INT_DIRECT_TARGET
#undef HYDRA_INT_DIRECT_TILE_BODY

// One conv range in the instruction set of Vec and Target.
template <typename Vec, typename Target>
struct IntConv : IntConvOperands<typename Vec::In, typename Vec::Weight> {
  using Vectors = Vec;
  static constexpr int kWideTilePixels = Vec::kWideTilePixels,
                       kWideTileBlocks = Vec::kWideTileBlocks;

  template <int R, int NB>
  void Tile(int p0, int block) const {
    Target::template Tile<R, NB>(*this, p0, block);
  }
  template <int R, int NB>
  static void Blocks(const IntConv& c, int p0, int p1, int block) {
    Target::template Run<R, NB>(c, p0, p1, block);
  }
};

template <typename Vec, typename Target>
void DirectRange(const ConvShape& s, const uint8_t* in_q, const int8_t* weight,
                 const float* w_scale, float x_scale, const ConvEpilogue& e, int p0, int p1,
                 int block0, int block1, float* out) {
  ConvShape padded = s;
  padded.in_channels = s.int8_channels();
  WalkTiles(IntConv<Vec, Target>{{padded, in_q, weight, w_scale, x_scale, e, out}}, p0, p1, block0,
            block1);
}

template <typename Vec, typename Target>
void Direct16Range(const ConvShape& s, const int16_t* in_q, const int16_t* weight,
                   const float* w_scale, float x_scale, const ConvEpilogue& e, int p0, int p1,
                   int block0, int block1, float* out) {
  WalkTiles(IntConv<Vec, Target>{{s, in_q, weight, w_scale, x_scale, e, out}}, p0, p1, block0,
            block1);
}

}  // namespace

void Conv2dInt8DirectRange(const ConvShape& s, const uint8_t* in_q, const int8_t* weight,
                           const float* w_scale, float x_scale, const ConvEpilogue& e, int p0,
                           int p1, int block0, int block1, float* out) {
  DirectRange<Zmm, Avx512VnniTarget>(s, in_q, weight, w_scale, x_scale, e, p0, p1, block0, block1,
                                     out);
}

void Conv2dInt8DirectRangeAvxVnni(const ConvShape& s, const uint8_t* in_q, const int8_t* weight,
                                  const float* w_scale, float x_scale, const ConvEpilogue& e,
                                  int p0, int p1, int block0, int block1, float* out) {
  DirectRange<Ymm, AvxVnniTarget>(s, in_q, weight, w_scale, x_scale, e, p0, p1, block0, block1,
                                  out);
}

void Conv2dInt8DirectRange7Bit(const ConvShape& s, const uint8_t* in_q, const int8_t* weight,
                               const float* w_scale, float x_scale, const ConvEpilogue& e, int p0,
                               int p1, int block0, int block1, float* out) {
  DirectRange<Ymm7, Avx2Target>(s, in_q, weight, w_scale, x_scale, e, p0, p1, block0, block1, out);
}

HYDRA_YMM_TARGET void QuantizePixels16(size_t n, const float* x, float scale, int16_t* q) {
  const __m256 inv = _mm256_set1_ps(1.f / scale), zero = _mm256_setzero_ps(),
               top = _mm256_set1_ps(255.f), half = _mm256_set1_ps(0.5f);
  size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    __m256i lanes[2];
    for (int h = 0; h < 2; ++h) {
      __m256 v = _mm256_mul_ps(_mm256_loadu_ps(x + i + 8 * h), inv);
      v = _mm256_min_ps(_mm256_max_ps(v, zero), top);  // NaN to 0, as the reference
      lanes[h] = _mm256_cvttps_epi32(_mm256_add_ps(v, half));
    }
    // packs works within 128-bit halves: put the eight pairs back in order.
    const __m256i packed = _mm256_permute4x64_epi64(_mm256_packs_epi32(lanes[0], lanes[1]), 0xD8);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(q + i), packed);
  }
  QuantizeU8(n - i, x + i, scale, q + i);
}

void Conv2dInt16Range(const ConvShape& s, const int16_t* in_q, const int16_t* weight,
                      const float* w_scale, float x_scale, const ConvEpilogue& e, int p0, int p1,
                      int block0, int block1, float* out) {
  Direct16Range<Zmm16Vnni, Avx512VnniTarget>(s, in_q, weight, w_scale, x_scale, e, p0, p1, block0,
                                             block1, out);
}

void Conv2dInt16RangeAvx512(const ConvShape& s, const int16_t* in_q, const int16_t* weight,
                            const float* w_scale, float x_scale, const ConvEpilogue& e, int p0,
                            int p1, int block0, int block1, float* out) {
  Direct16Range<Zmm16, Avx512Target>(s, in_q, weight, w_scale, x_scale, e, p0, p1, block0, block1,
                                     out);
}

void Conv2dInt16RangeAvx2(const ConvShape& s, const int16_t* in_q, const int16_t* weight,
                          const float* w_scale, float x_scale, const ConvEpilogue& e, int p0,
                          int p1, int block0, int block1, float* out) {
  Direct16Range<Ymm16, Avx2Target>(s, in_q, weight, w_scale, x_scale, e, p0, p1, block0, block1,
                                   out);
}

}  // namespace hydra::fast
#else
namespace hydra::fast {
void QuantizePixels16(size_t n, const float* x, float scale, int16_t* q) {
  QuantizeU8(n, x, scale, q);
}
}  // namespace hydra::fast
#endif  // x86-64
