// A conv's shape and fused epilogue, shared by every conv kernel family.
// Feature maps are dense float32 NHWC: [batch][H][W][C], channels fastest
// (batch = images of a shared trunk, run in one pass).
#pragma once

#include <cstddef>

namespace hydra {

struct ConvShape {
  int in_channels, in_height, in_width;
  int out_channels, kernel, stride, pad;
  int batch = 1;
  int out_height() const { return (in_height + 2 * pad - kernel) / stride + 1; }
  int out_width() const { return (in_width + 2 * pad - kernel) / stride + 1; }
  int patch() const { return in_channels * kernel * kernel; }             // GEMM depth
  int out_columns() const { return batch * out_height() * out_width(); }  // output pixels
  size_t in_pixels() const { return static_cast<size_t>(batch) * in_height * in_width; }
  // int8 convs: input channels padded with zeros to a multiple of 4 (whole
  // 4-byte groups), and the GEMM depth over them.
  int int8_channels() const { return (in_channels + 3) / 4 * 4; }
  int int8_patch() const { return int8_channels() * kernel * kernel; }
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
