// int8 convolution: the input quantized to uint8 pixel-major, im2col'd into
// VNNI-ordered panels, multiplied by the best GEMM variant the CPU has.
#include <algorithm>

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
  return GemmU8S8RowsPortable;
}

}  // namespace

size_t ConvInt8ScratchBytes(const ConvShape& s) {
  const size_t input = static_cast<size_t>(s.in_channels) * s.batch * s.in_height * s.in_width;
  return input + PackedBytes(s);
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
