// fp32 multiply-add throughput of one core on the widest vectors the
// kernels use (`hydra-rt bench --peak`): the roofline the direct conv is
// held against.
#pragma once

namespace hydra::fast {

struct FmaLoop {
  float (*run)(long iterations);  // returns a value so the work is kept
  double flops_per_iteration;
};
FmaLoop SelectFmaLoop();

}  // namespace hydra::fast
