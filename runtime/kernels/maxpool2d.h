// Max pooling over NHWC maps (padding taps ignored).
#pragma once

#include <cstddef>

namespace hydra {

namespace ref {
void MaxPool2d(int images, int height, int width, int channels, int kernel, int stride, int pad,
               const float* in, float* out);
}  // namespace ref
// The vectorized 3x3 / 2 pool is the kernel table's maxpool3x3s2.

}  // namespace hydra
