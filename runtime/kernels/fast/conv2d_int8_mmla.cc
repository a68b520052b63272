// Direct int8 conv on aarch64 with USMMLA (I8MM: the uint8 x int8 form of
// SMMLA) on the pixel-major uint8 input, bitwise ref::Conv2dInt8: the tile of
// mmla_tile.h, each instruction two pixels' next 8 row bytes by two channels'
// weights for them (PackConvInt8Octets): 32 multiply-adds. The sums are exact
// and the epilogue is ref::Conv2dInt8's (this file is built without FP
// contraction, so the product and the sum round apart). Its code carries the
// I8MM target; the kernel table holds it only at armv86.
#include "kernels/conv2d_int8.h"

#if defined(__aarch64__)
#include <arm_neon.h>

#pragma GCC push_options
#pragma GCC target("arch=armv8.2-a+i8mm")
#include "kernels/fast/mmla_tile.h"

namespace hydra::fast {
namespace {

struct UsmmlaOp : Int8ConvOperands {
  using T = uint8_t;
  using W = int8_t;
  using Acc = int32x4_t;
  static constexpr int kGroup = 8;

  static Acc Mac(Acc acc, uint8x16_t x, uint8x16_t w) {
    return vusmmlaq_s32(acc, x, vreinterpretq_s8_u8(w));
  }

  // A row of int8_channels() (a multiple of 4) ends half way through an octet.
  template <int R, int P>
  void Tail(int n, const W* w, const T* const (&x)[R], int at,
            Acc (&acc)[P][mmla::kChannelPairs]) const {
    mmla::PartialGroup<UsmmlaOp, R>(n, w, x, at, acc);
  }

  // float(sums) * (w_scale * x_scale) + bias (0 without one) [+ residual], ReLU.
  void Finish(int32x4_t sums, size_t o, int channel) const {
    const float32x4_t scale = vmulq_f32(vld1q_f32(w_scale + channel), vdupq_n_f32(x_scale));
    float32x4_t y = vaddq_f32(vmulq_f32(vcvtq_f32_s32(sums), scale),
                              e.bias ? vld1q_f32(e.bias + channel) : vdupq_n_f32(0.f));
    if (e.residual) y = vaddq_f32(y, vld1q_f32(e.residual + o));
    if (e.relu) y = vbslq_f32(vcltzq_f32(y), vdupq_n_f32(0.f), y);  // y < 0 ? 0 : y
    vst1q_f32(out + o, y);
  }
};

}  // namespace

void Conv2dInt8MmlaRange(const ConvShape& s, const uint8_t* in_q, const int8_t* weight,
                         const float* w_scale, float x_scale, const ConvEpilogue& e, int p0, int p1,
                         int block0, int block1, float* out) {
  ConvShape padded = s;
  padded.in_channels = s.int8_channels();
  WalkTiles(mmla::Conv<UsmmlaOp>{{{padded, in_q, weight, w_scale, x_scale, e, out}}}, p0, p1,
            block0, block1);
}

}  // namespace hydra::fast
#pragma GCC pop_options
#endif  // __aarch64__
