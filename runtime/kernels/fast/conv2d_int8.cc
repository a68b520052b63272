// int8 convolution: the NHWC input quantized to uint8, im2col'd into
// VNNI-ordered panels, multiplied by the best GEMM variant the CPU has into a
// channel-major product, transposed into the NHWC output.
#include <algorithm>

#include "kernels/fast/cpu_features.h"
#include "kernels/fast/gemm_u8s8.h"
#include "kernels/quantize.h"

namespace hydra::fast {
namespace {

size_t PackedBytes(const ConvShape& s) {
  return static_cast<size_t>(s.int8_patch()) * GemmPanels(s.out_columns()) * kU8Panel;
}

GemmU8S8Fn SelectGemm() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (Cpu().avx512_vnni) return GemmU8S8Vnni;
  if (Cpu().avx2_fma) return GemmU8S8Avx2;
#endif
#if defined(__aarch64__)
  if (Cpu().dotprod) return GemmU8S8Dot;
#endif
  return GemmU8S8Portable;
}

}  // namespace

size_t ConvInt8ScratchBytes(const ConvShape& s) {
  return Int8Scratch::ProductBytes(s) + s.int8_channels() * s.in_pixels() + PackedBytes(s);
}

Int8Scratch::Int8Scratch(const ConvShape& s, uint8_t* scratch)
    : product(reinterpret_cast<float*>(scratch)),
      in_q(scratch + ProductBytes(s)),
      packed(in_q + s.int8_channels() * s.in_pixels()) {}

void GemmU8S8Panels(int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a,
                    const uint8_t* b_packed, const float* w_scale, float x_scale,
                    const ConvEpilogue& e, float* c) {
  static const GemmU8S8Fn impl = SelectGemm();
  impl(row0, row1, panel0, panel1, n, k, a, b_packed, w_scale, x_scale, e, c);
}

void Im2colGemmU8S8Panels(const ConvShape& s, const uint8_t* in_q, int panel0, int panel1,
                          const int8_t* weight, const float* w_scale, float x_scale,
                          const ConvEpilogue& e, uint8_t* packed, float* out) {
  const int n = s.out_columns();
  for (int p = panel0; p < panel1; ++p) {
    Im2colU8Columns(s, in_q, p * kU8Panel, std::min(n, (p + 1) * kU8Panel), packed);
    GemmU8S8Panels(0, s.out_channels, p, p + 1, n, s.int8_patch(), weight, packed, w_scale, x_scale,
                   e, out);
  }
}

void Conv2dInt8(const ConvShape& s, const float* in, const int8_t* weight, const float* w_scale,
                const ConvEpilogue& e, uint8_t* scratch, float* out) {
  const Int8Scratch parts(s, scratch);
  const float x_scale = U8Scale(s.in_channels * s.in_pixels(), in);
  QuantizeToPixelMajor(s, in, x_scale, 0, s.in_pixels(), parts.in_q);
  ConvEpilogue bias_only;
  bias_only.bias = e.bias;
  Im2colGemmU8S8Panels(s, parts.in_q, 0, GemmPanels(s.out_columns()), weight, w_scale, x_scale,
                       bias_only, parts.packed, parts.product);
  TransposeToNhwc(s.out_channels, s.out_columns(), parts.product, e, 0, s.out_columns(), out);
}

}  // namespace hydra::fast
