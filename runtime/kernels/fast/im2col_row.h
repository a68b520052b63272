// One image's part of an im2col row, shared by the fp32 and int8 convs.
#pragma once

#include <algorithm>
#include <cstring>

#include "kernels/kernels.h"

namespace hydra::fast {

// The output positions of one image read from input plane `plane` under
// kernel offset (ky, kx); positions over the padding get T{0} (a real zero
// in both fp32 and the zero-point-free uint8 quantization).
template <typename T>
void BuildIm2colRow(const ConvShape& s, const T* plane, int ky, int kx, T* row) {
  const int oh = s.out_height(), ow = s.out_width();
  // x range whose input column lies inside the image
  const int first = kx - s.pad;  // input column of x = 0
  int x0 = first >= 0 ? 0 : (-first + s.stride - 1) / s.stride;
  int x1 = (s.in_width - 1 - first) >= 0 ? (s.in_width - 1 - first) / s.stride + 1 : 0;
  x0 = std::min(x0, ow);
  x1 = std::clamp(x1, x0, ow);
  for (int y = 0; y < oh; ++y) {
    T* dst = row + static_cast<size_t>(y) * ow;
    const int iy = y * s.stride - s.pad + ky;
    if (iy < 0 || iy >= s.in_height) {
      std::fill(dst, dst + ow, T{0});
      continue;
    }
    const T* src = plane + static_cast<size_t>(iy) * s.in_width + first;
    std::fill(dst, dst + x0, T{0});
    if (s.stride == 1) {
      std::memcpy(dst + x0, src + x0, sizeof(T) * (x1 - x0));
    } else {
      for (int x = x0; x < x1; ++x) dst[x] = src[x * s.stride];
    }
    std::fill(dst + x1, dst + ow, T{0});
  }
}

}  // namespace hydra::fast
