// Convolution as im2col into arena scratch + the fast GEMM. The im2col matrix
// is written panel-major (GemmPackedB layout) so the GEMM streams it
// sequentially; each row is first built in a row buffer at the scratch end.
#include <algorithm>
#include <cstring>

#include "kernels/fast/im2col_row.h"
#include "kernels/kernels.h"

namespace hydra::fast {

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
      BuildIm2colRow(s, in + (static_cast<size_t>(ci) * s.batch + b) * in_plane, ky, kx,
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
