// int8 convolution: the input quantized to uint8 pixel-major, im2col'd into
// VNNI-ordered panels, multiplied by the best GEMM variant the CPU has.
#include <algorithm>
#include <cstring>

#include "kernels/fast/cpu_features.h"
#include "kernels/fast/gemm_u8s8.h"
#include "kernels/quantize.h"

namespace hydra::fast {
namespace {

size_t PackedBytes(const ConvShape& s) {
  return static_cast<size_t>(s.patch()) * GemmPanels(s.out_columns()) * kU8Panel;
}

GemmU8S8Fn SelectGemm() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (Cpu().avx512_vnni) return GemmU8S8RowsVnni;
#endif
#if defined(__aarch64__)
  if (Cpu().dotprod) return GemmU8S8RowsDot;
#endif
  return GemmU8S8RowsPortable;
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
    uint8_t* dst = packed + (static_cast<size_t>(j / kU8Panel) * kq * kU8Panel + j % kU8Panel) * 4;
    for (int ky = 0; ky < k; ++ky) {
      const int iy = y * s.stride - s.pad + ky;
      for (int kx = 0; kx < k; ++kx) {
        const int ix = x * s.stride - s.pad + kx;
        uint8_t* d = dst + static_cast<size_t>((ky * k + kx) * c4) * kU8Panel * 4;
        if (iy < 0 || iy >= s.in_height || ix < 0 || ix >= s.in_width) {
          for (int q = 0; q < c4; ++q) std::memset(d + q * kU8Panel * 4, 0, 4);
          continue;
        }
        const uint8_t* src =
            in_q + ((static_cast<size_t>(b) * s.in_height + iy) * s.in_width + ix) * s.in_channels;
        for (int q = 0; q < c4; ++q) std::memcpy(d + q * kU8Panel * 4, src + 4 * q, 4);
      }
    }
  }
}

void GemmU8S8Rows(int row0, int row1, int n, int k, const int8_t* a, const uint8_t* b_packed,
                  const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  static const GemmU8S8Fn impl = SelectGemm();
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
