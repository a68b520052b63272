// The integer convs' reference (int8 and int16): exact int32 sums of weight *
// quantized input over each window (padding 0), then
// out = float(sum) * (w_scale[c] * x_scale) + bias [+ residual] [ReLU].
#pragma once

#include <cstdint>

#include "kernels/reference/window_sum.h"

namespace hydra::ref {

// `in_q` [batch][H][W][Cin]; `weight` canonical, [Cout][Cin][k][k].
template <typename In, typename Weight>
void IntegerConv(const ConvShape& s, const In* in_q, const Weight* weight, const float* w_scale,
                 float x_scale, const ConvEpilogue& e, float* out) {
  WindowSums<int32_t>(s, in_q, weight, [&](int32_t acc, int co, size_t at) {
    float v = static_cast<float>(acc) * (w_scale[co] * x_scale) + (e.bias ? e.bias[co] : 0.f);
    if (e.residual) v += e.residual[at];
    out[at] = (e.relu && v < 0.f) ? 0.f : v;
  });
}

}  // namespace hydra::ref
