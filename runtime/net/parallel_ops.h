// The fast kernels split across a WorkerPool. Splits are static and aligned
// to the kernels' row blocks, so outputs are bitwise identical for any
// worker count.
#pragma once

#include "kernels/kernels.h"
#include "util/worker_pool.h"

namespace hydra {

// [begin, end) of part `index` of `count` over `total` items, cut at
// multiples of `align`.
void SplitRange(int total, int align, int index, int count, int* begin, int* end);

// `scratch` holds fast::ConvScratchFloats(s, pool->workers()) floats.
void ParallelConv(WorkerPool* pool, const ConvShape& s, const float* in, const float* weight,
                  const ConvEpilogue& e, float* scratch, float* out);
void ParallelLinear(WorkerPool* pool, int n, int k, const float* w, const float* b, const float* x,
                    float* y);

}  // namespace hydra
