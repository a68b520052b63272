#include "kernels/conv2d_int16.h"
#include "kernels/reference/integer_conv.h"

namespace hydra::ref {

void Conv2dInt16(const ConvShape& s, const int16_t* in_q, const int16_t* weight,
                 const float* w_scale, float x_scale, const ConvEpilogue& e, float* out) {
  IntegerConv(s, in_q, weight, w_scale, x_scale, e, out);
}

}  // namespace hydra::ref
