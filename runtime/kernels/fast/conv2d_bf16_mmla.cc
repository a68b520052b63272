// bf16 compute conv on aarch64 with BFMMLA, bitwise ref::Conv2dBf16 with
// Bf16Dot::kBfdot (kernels/conv2d_bf16.h): the tile of mmla_tile.h, each
// instruction two pixels' next 4 row values by two channels' weights for them
// (PackConvRowQuads): 16 multiply-adds. Per output, BFMMLA takes the quad's
// two value pairs in order, each one BFDOT lane step (BfdotPair), so the
// steps are the reference's. A row that ends one or two values into a quad
// takes its last pair (a lone value with a zero) as one BFDOT step per pixel
// and channel: a second, zero pair would be one step more than the
// reference's, and turn a -0 sum (a tiny negative one, flushed) into +0.
// Three values are two pairs, the second ending in a zero as the reference
// appends. Its
// code carries the BF16 target; the kernel table holds it only at armv86.
#include "kernels/conv2d_bf16.h"

#if defined(__aarch64__)
#include <arm_neon.h>

#include <cstring>

#pragma GCC push_options
#pragma GCC target("arch=armv8.2-a+bf16")
#include "kernels/fast/mmla_tile.h"

namespace hydra::fast {
namespace {

struct BfmmlaOp : Bf16ConvOperands {
  using T = uint16_t;
  using W = uint16_t;
  using Acc = float32x4_t;
  static constexpr int kGroup = 4;

  static Acc Mac(Acc acc, uint8x16_t x, uint8x16_t w) {
    return vbfmmlaq_f32(acc, vreinterpretq_bf16_u8(x), vreinterpretq_bf16_u8(w));
  }

  template <int R, int P>
  void Tail(int n, const W* w, const T* const (&x)[R], int at,
            Acc (&acc)[P][mmla::kChannelPairs]) const {
    if (n == 3) return mmla::PartialGroup<BfmmlaOp, R>(n, w, x, at, acc);
    // One pair: pixel lanes [a, a, b, b] against channel lanes [c, d, c, d]
    // (the quad's first pair of each channel; its second is zero).
    bfloat16x8_t wv[mmla::kChannelPairs];
    for (int q = 0; q < mmla::kChannelPairs; ++q) {
      const uint32x4_t quads = vld1q_u32(reinterpret_cast<const uint32_t*>(w + 8 * q));
      wv[q] = vreinterpretq_bf16_u32(vuzp1q_u32(quads, quads));
    }
    for (int p = 0; p < P; ++p) {
      uint16_t a[2] = {}, b[2] = {};
      std::memcpy(a, x[2 * p] + at, n * sizeof(T));
      std::memcpy(b, mmla::Second(x, p) + at, n * sizeof(T));
      uint32_t pa, pb;
      std::memcpy(&pa, a, 4);
      std::memcpy(&pb, b, 4);
      const bfloat16x8_t xv = vreinterpretq_bf16_u32(vcombine_u32(vdup_n_u32(pa), vdup_n_u32(pb)));
      for (int q = 0; q < mmla::kChannelPairs; ++q) acc[p][q] = vbfdotq_f32(acc[p][q], xv, wv[q]);
    }
  }

  // sums + bias [+ residual], ReLU.
  void Finish(float32x4_t y, size_t o, int channel) const {
    if (e.bias) y = vaddq_f32(y, vld1q_f32(e.bias + channel));
    if (e.residual) y = vaddq_f32(y, vld1q_f32(e.residual + o));
    if (e.relu) y = vbslq_f32(vcltzq_f32(y), vdupq_n_f32(0.f), y);  // y < 0 ? 0 : y
    vst1q_f32(out + o, y);
  }
};

}  // namespace

void Conv2dBf16MmlaRange(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
                         const ConvEpilogue& e, int p0, int p1, int block0, int block1,
                         float* out) {
  WalkTiles(mmla::Conv<BfmmlaOp>{{{s, in, weight, e, out}}}, p0, p1, block0, block1);
}

}  // namespace hydra::fast
#pragma GCC pop_options
#endif  // __aarch64__
