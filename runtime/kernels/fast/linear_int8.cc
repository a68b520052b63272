// int8 GEMV: int8 weights x uint8 activations (signed ones offset by 128),
// corrected by zero_point * row sum; the best variant the CPU has.
#include "kernels/fast/linear_int8.h"
#include "kernels/kernel_table.h"

namespace hydra {

void InitLinearInt8(CpuLevel level, KernelTable* t) {
  t->linear_int8 = fast::LinearInt8RowsPortable;
  t->linear_int8_isa = "portable";
#if defined(__x86_64__) && defined(__GNUC__)
  if (HasAvx512Vnni(level)) {
    t->linear_int8 = fast::LinearInt8RowsVnni;
    t->linear_int8_isa = "avx512vnni";
  } else if (HasAvx2(level)) {
    t->linear_int8 = fast::LinearInt8RowsAvx2;
    t->linear_int8_isa = "avx2";
  }
#endif
#if defined(__aarch64__)
  if (HasDotprod(level)) {
    t->linear_int8 = fast::LinearInt8RowsDot;
    t->linear_int8_isa = "dotprod";
  }
#endif
}

}  // namespace hydra
