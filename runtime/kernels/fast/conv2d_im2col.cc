// Convolution as im2col into arena scratch + the fast GEMM. The im2col matrix
// is written panel-major (GemmPackedB layout) so the GEMM streams it
// sequentially; each row is first built in a row buffer at the scratch end.
#include <algorithm>
#include <cstring>

#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

// The part of one im2col row that belongs to one image: its output positions
// read from input plane `plane` under kernel offset (ky, kx).
void BuildRow(const ConvShape& s, const float* plane, int ky, int kx, float* row) {
  const int oh = s.out_height(), ow = s.out_width();
  // x range whose input column lies inside the image
  const int first = kx - s.pad;  // input column of x = 0
  int x0 = first >= 0 ? 0 : (-first + s.stride - 1) / s.stride;
  int x1 = (s.in_width - 1 - first) >= 0 ? (s.in_width - 1 - first) / s.stride + 1 : 0;
  x0 = std::min(x0, ow);
  x1 = std::clamp(x1, x0, ow);
  for (int y = 0; y < oh; ++y) {
    float* dst = row + static_cast<size_t>(y) * ow;
    const int iy = y * s.stride - s.pad + ky;
    if (iy < 0 || iy >= s.in_height) {
      std::fill(dst, dst + ow, 0.f);
      continue;
    }
    const float* src = plane + static_cast<size_t>(iy) * s.in_width + first;
    std::fill(dst, dst + x0, 0.f);
    if (s.stride == 1) {
      std::memcpy(dst + x0, src + x0, sizeof(float) * (x1 - x0));
    } else {
      for (int x = x0; x < x1; ++x) dst[x] = src[x * s.stride];
    }
    std::fill(dst + x1, dst + ow, 0.f);
  }
}

}  // namespace

size_t ConvScratchFloats(const ConvShape& s, int workers) {
  const int n = s.out_columns();
  return static_cast<size_t>(s.patch()) * GemmPanels(n) * kGemmPanel +
         static_cast<size_t>(workers) * n;
}

void Im2colRows(const ConvShape& s, const float* in, int row0, int row1, float* scratch,
                float* row_buffer) {
  const int n = s.out_columns(), k = s.kernel, depth = s.patch();
  const int panels = GemmPanels(n);
  const size_t in_plane = static_cast<size_t>(s.in_height) * s.in_width;
  const size_t out_plane = static_cast<size_t>(s.out_height()) * s.out_width();
  for (int kk = row0; kk < row1; ++kk) {
    const int ci = kk / (k * k), ky = kk / k % k, kx = kk % k;
    for (int b = 0; b < s.batch; ++b)
      BuildRow(s, in + (static_cast<size_t>(ci) * s.batch + b) * in_plane, ky, kx,
               row_buffer + b * out_plane);
    for (int p = 0; p < panels; ++p) {
      const int cols = std::min(kGemmPanel, n - p * kGemmPanel);
      std::memcpy(scratch + (static_cast<size_t>(p) * depth + kk) * kGemmPanel,
                  row_buffer + p * kGemmPanel, sizeof(float) * cols);
    }
  }
}

void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* scratch, float* out) {
  const int n = s.out_columns();
  float* row = scratch + static_cast<size_t>(s.patch()) * GemmPanels(n) * kGemmPanel;
  Im2colRows(s, in, 0, s.patch(), scratch, row);
  Gemm(s.out_channels, n, s.patch(), weight, scratch, e, out);
}

}  // namespace hydra::fast
