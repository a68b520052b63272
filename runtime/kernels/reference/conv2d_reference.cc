#include "kernels/conv2d.h"
#include "kernels/reference/window_sum.h"

namespace hydra::ref {

void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* out) {
  WindowSums<float>(s, in, weight,
                    [&](float acc, int co, size_t at) { out[at] = e.Apply(acc, co, at); });
}

}  // namespace hydra::ref
