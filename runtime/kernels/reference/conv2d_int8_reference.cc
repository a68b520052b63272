#include <vector>

#include "kernels/conv2d_int8.h"
#include "kernels/quantize.h"
#include "kernels/reference/integer_conv.h"

namespace hydra::ref {

void Conv2dInt8(const ConvShape& s, const float* in, const int8_t* weight, const float* w_scale,
                const ConvEpilogue& e, float* out) {
  const size_t in_n = static_cast<size_t>(s.in_channels) * s.in_pixels();
  std::vector<uint8_t> q(in_n);  // reference path: clarity over allocation
  const float x_scale = U8Scale(in_n, in);
  QuantizeU8(in_n, in, x_scale, q.data());
  IntegerConv(s, q.data(), weight, w_scale, x_scale, e, out);
}

}  // namespace hydra::ref
