// int8 convolution: the NHWC input quantized to uint8, im2col'd into
// VNNI-ordered panels, multiplied by the best GEMM variant the CPU has into a
// channel-major product, transposed into the NHWC output.
#include <algorithm>

#include "kernels/conv2d_int16.h"
#include "kernels/fast/gemm_u8s8.h"
#include "kernels/quantize.h"

namespace hydra::fast {
namespace {

size_t PackedBytes(const ConvShape& s) {
  return static_cast<size_t>(s.int8_patch()) * GemmPanels(s.out_columns()) * kU8Panel;
}

}  // namespace

size_t ConvInt8ScratchBytes(const ConvShape& s) {
  return Int8Scratch::ProductBytes(s) + s.int8_channels() * s.in_pixels() + PackedBytes(s);
}

Int8Scratch::Int8Scratch(const ConvShape& s, uint8_t* scratch)
    : product(reinterpret_cast<float*>(scratch)),
      in_q(scratch + ProductBytes(s)),
      packed(in_q + s.int8_channels() * s.in_pixels()) {}

void QuantizeToPixelMajor(const KernelTable& k, const ConvShape& s, const float* in, float x_scale,
                          size_t p0, size_t p1, uint8_t* in_q) {
  k.quantize_pixels(s.in_channels, s.int8_channels(), in, 1.f / x_scale, p0, p1, in_q);
}

void Im2colU8Columns(const KernelTable& k, const ConvShape& s, const uint8_t* in_q, int j0, int j1,
                     uint8_t* packed) {
  k.im2col_u8(s, in_q, j0, j1, packed);
}

void Im2colGemmU8S8Panels(const KernelTable& k, const ConvShape& s, const uint8_t* in_q, int panel0,
                          int panel1, const int8_t* weight, const float* w_scale, float x_scale,
                          const ConvEpilogue& e, uint8_t* packed, float* out) {
  const int n = s.out_columns();
  for (int p = panel0; p < panel1; ++p) {
    k.im2col_u8(s, in_q, p * kU8Panel, std::min(n, (p + 1) * kU8Panel), packed);
    k.gemm_u8s8(0, s.out_channels, p, p + 1, n, s.int8_patch(), weight, packed, w_scale, x_scale, e,
                out);
  }
}

void Conv2dInt8(const KernelTable& k, const ConvShape& s, const float* in, const int8_t* weight,
                const float* w_scale, const ConvEpilogue& e, uint8_t* scratch, float* out) {
  const Int8Scratch parts(s, scratch);
  const float x_scale = U8Scale(s.in_channels * s.in_pixels(), in);
  QuantizeToPixelMajor(k, s, in, x_scale, 0, s.in_pixels(), parts.in_q);
  ConvEpilogue bias_only;
  bias_only.bias = e.bias;
  Im2colGemmU8S8Panels(k, s, parts.in_q, 0, GemmPanels(s.out_columns()), weight, w_scale, x_scale,
                       bias_only, parts.packed, parts.product);
  TransposeToNhwc(s.out_channels, s.out_columns(), parts.product, e, 0, s.out_columns(), out);
}

}  // namespace hydra::fast

namespace hydra {

void InitConvInt8(CpuLevel level, KernelTable* t) {
  t->gemm_u8s8 = fast::GemmU8S8Portable;
  t->gemm_u8s8_isa = "portable";
#if defined(__x86_64__) && defined(__GNUC__)
  if (HasAvx512Vnni(level)) {
    t->gemm_u8s8 = fast::GemmU8S8Vnni;
    t->gemm_u8s8_isa = "avx512vnni";
    t->conv_int8_direct = fast::Conv2dInt8DirectRange;
    t->conv_int8_direct_isa = "avx512vnni";
  } else if (HasAvxVnni(level)) {
    t->gemm_u8s8 = fast::GemmU8S8Avx2;
    t->gemm_u8s8_isa = "avx2";
    t->conv_int8_direct = fast::Conv2dInt8DirectRangeAvxVnni;
    t->conv_int8_direct_isa = "avxvnni";
  } else if (HasAvx2(level)) {
    t->gemm_u8s8 = fast::GemmU8S8Avx2;
    t->gemm_u8s8_isa = "avx2";
    t->conv_int8_direct7 = fast::Conv2dInt8DirectRange7Bit;
    t->conv_int8_direct7_isa = "avx2";
  }
  t->conv_int16_isa = "reference";
  if (HasAvx512Vnni(level)) {
    t->conv_int16 = fast::Conv2dInt16Range;
    t->conv_int16_isa = "avx512vnni";
  } else if (HasAvx512(level)) {
    t->conv_int16 = fast::Conv2dInt16RangeAvx512;
    t->conv_int16_isa = "avx512";
  } else if (HasAvx2(level)) {
    t->conv_int16 = fast::Conv2dInt16RangeAvx2;
    t->conv_int16_isa = "avx2";
  }
#else
  t->conv_int16_isa = "reference";
#endif
#if defined(__aarch64__)
  if (HasDotprod(level)) {
    t->gemm_u8s8 = fast::GemmU8S8Dot;
    t->gemm_u8s8_isa = "dotprod";
  }
  if (HasArmv86(level)) {
    t->conv_int8_direct = fast::Conv2dInt8MmlaRange;
    t->conv_int8_direct_isa = "usmmla neon";
    t->int8_direct_layout = Int8DirectLayout::kOctets;
  }
#endif
  t->im2col_u8 = fast::Im2colU8For(level);
  t->quantize_pixels = fast::QuantizePixelsFor(level);
}

}  // namespace hydra
