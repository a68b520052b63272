// A conv's shape and fused epilogue, shared by every conv kernel family.
// Feature maps are dense float32 NHWC: [batch][H][W][C], channels fastest
// (batch = images of a shared trunk, run in one pass).
#pragma once

#include <cstddef>

namespace hydra {

struct ConvShape {
  int in_channels = 0, in_height = 0, in_width = 0;
  int out_channels = 0, kernel = 1, stride = 1, pad = 0;
  int batch = 1;
  // Named fields, for building one readably:
  //   ConvShape{}.InChannels(3).InSize(h, w).OutChannels(64).Kernel(7).Stride(2).Pad(3)
  constexpr ConvShape InChannels(int c) const { return With(&ConvShape::in_channels, c); }
  constexpr ConvShape InSize(int height, int width) const {
    return With(&ConvShape::in_height, height).With(&ConvShape::in_width, width);
  }
  constexpr ConvShape OutChannels(int c) const { return With(&ConvShape::out_channels, c); }
  constexpr ConvShape Kernel(int k) const { return With(&ConvShape::kernel, k); }
  constexpr ConvShape Stride(int s) const { return With(&ConvShape::stride, s); }
  constexpr ConvShape Pad(int p) const { return With(&ConvShape::pad, p); }
  constexpr ConvShape Batch(int b) const { return With(&ConvShape::batch, b); }

  int out_height() const { return (in_height + 2 * pad - kernel) / stride + 1; }
  int out_width() const { return (in_width + 2 * pad - kernel) / stride + 1; }
  int patch() const { return in_channels * kernel * kernel; }             // GEMM depth
  int out_columns() const { return batch * out_height() * out_width(); }  // output pixels
  size_t in_pixels() const { return static_cast<size_t>(batch) * in_height * in_width; }
  // int8 convs: input channels padded with zeros to a multiple of 4 (whole
  // 4-byte groups), and the GEMM depth over them.
  int int8_channels() const { return (in_channels + 3) / 4 * 4; }
  int int8_patch() const { return int8_channels() * kernel * kernel; }

 private:
  constexpr ConvShape With(int ConvShape::*field, int value) const {
    ConvShape s = *this;
    s.*field = value;
    return s;
  }
};

// The fast f32 and f16 convs' packed weights are blocked by 16 output
// channels, input channel next: [Cout / 16][k][k][Cin][16] (element
// (o, i, ky, kx) at (((o / 16 * k + ky) * k + kx) * Cin + i) * 16 + o % 16),
// so the 16 weights one input value meets are one contiguous vector. Cout
// must be a multiple of 16 (every ResNet-18 conv is).
constexpr int kConvBlock = 16;
inline size_t ConvWeightIndex(const ConvShape& s, int o, int i, int ky, int kx) {
  const int k = s.kernel;
  return ((static_cast<size_t>(o / kConvBlock) * k + ky) * k * s.in_channels +
          static_cast<size_t>(kx) * s.in_channels + i) *
             kConvBlock +
         o % kConvBlock;
}

// out = act(conv(in, weight) + bias [+ residual]). The residual has the
// output's layout.
struct ConvEpilogue {
  const float* bias = nullptr;      // [Cout]
  const float* residual = nullptr;  // [batch, OH, OW, Cout] or nullptr
  bool relu = false;

  // Output `at` (channel `channel`) from its sum: + bias, + residual, ReLU,
  // in that order (the reference kernels' epilogue).
  float Apply(float sum, int channel, size_t at) const {
    if (bias) sum += bias[channel];
    if (residual) sum += residual[at];
    return (relu && sum < 0.f) ? 0.f : sum;
  }
};

}  // namespace hydra
