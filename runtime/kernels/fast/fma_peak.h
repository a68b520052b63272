// fp32 multiply-add throughput of one core on the widest vectors the
// kernels use (`hydra-rt bench --peak`): the roofline the direct conv is
// held against. The loop itself is the kernel table's fma_chains.
#pragma once

#include "kernels/kernel_table.h"

namespace hydra {

// Floating-point operations of one iteration of t.fma_chains.
double FmaFlopsPerIteration(const KernelTable& t);

}  // namespace hydra
