// Max pooling over NHWC maps (padding taps ignored).
#pragma once

#include <cstddef>

namespace hydra {

namespace ref {
void MaxPool2d(int images, int height, int width, int channels, int kernel, int stride, int pad,
               const float* in, float* out);
}  // namespace ref

namespace fast {
// ref::MaxPool2d with kernel 3, stride 2, pad 1, output rows [row0, row1)
// (over images x OH).
void MaxPool3x3s2Rows(int height, int width, int channels, int row0, int row1, const float* in,
                      float* out);
}  // namespace fast

}  // namespace hydra
