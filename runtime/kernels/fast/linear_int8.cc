// int8 GEMV: int8 weights x uint8 activations (signed ones offset by 128),
// corrected by zero_point * row sum; the best variant the CPU has.
#include "kernels/fast/linear_int8.h"
#include "kernels/fast/cpu_features.h"
#include "kernels/kernels.h"

namespace hydra::fast {
namespace {

LinearInt8Fn Select() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (Cpu().avx512_vnni) return LinearInt8RowsVnni;
  if (Cpu().avx2_fma) return LinearInt8RowsAvx2;
#endif
#if defined(__aarch64__)
  if (Cpu().dotprod) return LinearInt8RowsDot;
#endif
  return LinearInt8RowsPortable;
}

}  // namespace

void LinearInt8Rows(int row0, int row1, int k, const int8_t* w, const float* w_scale,
                    const int32_t* row_sums, const uint8_t* x_u8, int zero_point, float x_scale,
                    const float* b, float* y) {
  static const LinearInt8Fn impl = Select();
  impl(row0, row1, k, w, w_scale, row_sums, x_u8, zero_point, x_scale, b, y);
}

}  // namespace hydra::fast
