// The direct convs' input windows (fp32 and f16 share them): each output
// pixel reads its own window of the NHWC input, so a tile of pixels may span
// rows and images. A kernel row is k * Cin contiguous values (NHWC): read in
// place when inside the image, zeros above or below it, and copied with its
// padding taps zeroed when it crosses the left or right border. Either way
// every output sees the same values in the same order.
#pragma once

#include <cstddef>

#include "kernels/conv2d.h"

namespace hydra::fast {

// Pixels per chunk: a chunk's inputs stay in cache across the channel blocks.
constexpr int kConvChunkPixels = 96;

// Hidden by name: a shared libhydra_rt would export an inline variable
// (a GNU unique symbol) despite -fvisibility=hidden.
template <typename T>
alignas(64)
    __attribute__((visibility("hidden"))) inline constexpr T kZeroRow[kDirectConvMaxRow] = {};

// The windows of output pixels p0 .. p0 + R - 1.
template <typename T, int R>
struct TileWindows {
  const T* image[R];  // the pixel's input image
  int y0[R], x0[R];   // its window's top row and left column (may be padding)
  bool one_row;       // all in one output row, every window inside the columns

  TileWindows(const ConvShape& s, const T* in, int p0) {
    const int oh = s.out_height(), ow = s.out_width();
    const size_t image_values = static_cast<size_t>(s.in_height) * s.in_width * s.in_channels;
    int b = p0 / (oh * ow), y = p0 / ow % oh, x = p0 % ow;  // then stepped: no division per pixel
    for (int r = 0; r < R; ++r) {
      image[r] = in + b * image_values;
      y0[r] = y * s.stride - s.pad;
      x0[r] = x * s.stride - s.pad;
      if (++x == ow) {
        x = 0;
        if (++y == oh) y = 0, ++b;
      }
    }
    one_row = image[0] == image[R - 1] && y0[0] == y0[R - 1] && x0[0] >= 0 &&
              x0[R - 1] + s.kernel <= s.in_width;
  }

  // x[r] = pixel r's kernel row ky (k * Cin values); `buffer` holds the
  // border rows' copies.
  __attribute__((always_inline)) void Rows(const ConvShape& s, int ky,
                                           T (&buffer)[R][kDirectConvMaxRow],
                                           const T* (&x)[R]) const {
    const int k = s.kernel, cin = s.in_channels;
    if (one_row) {  // pixel r's kernel row is the first one's plus r * stride * Cin
      const int iy = y0[0] + ky;
      if (iy < 0 || iy >= s.in_height) {
        for (int r = 0; r < R; ++r) x[r] = kZeroRow<T>;
        return;
      }
      const T* base = image[0] + (static_cast<size_t>(iy) * s.in_width + x0[0]) * cin;
      for (int r = 0; r < R; ++r) x[r] = base + static_cast<size_t>(r) * s.stride * cin;
      return;
    }
    for (int r = 0; r < R; ++r) {
      const int iy = y0[r] + ky;
      if (iy < 0 || iy >= s.in_height) {
        x[r] = kZeroRow<T>;
        continue;
      }
      const T* line = image[r] + static_cast<size_t>(iy) * s.in_width * cin;
      if (x0[r] >= 0 && x0[r] + k <= s.in_width) {
        x[r] = line + static_cast<size_t>(x0[r]) * cin;
        continue;
      }
      for (int kx = 0; kx < k; ++kx) {
        const int ix = x0[r] + kx;
        const T* src =
            ix >= 0 && ix < s.in_width ? line + static_cast<size_t>(ix) * cin : kZeroRow<T>;
        for (int c = 0; c < cin; ++c) buffer[r][kx * cin + c] = src[c];
      }
      x[r] = buffer[r];
    }
  }
};

}  // namespace hydra::fast
