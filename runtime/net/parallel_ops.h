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

void ParallelConv(WorkerPool* pool, const ConvShape& s, const float* in, const float* weight,
                  const ConvEpilogue& e, float* out);
// Winograd (kernels.h) with transformed weights `u`; `scratch` holds
// fast::WinogradScratchFloats(s) floats per worker.
void ParallelConvWinograd(WorkerPool* pool, const ConvShape& s, const float* in, const float* u,
                          const ConvEpilogue& e, float* scratch, float* out);
void ParallelMaxPool3x3s2(WorkerPool* pool, int images, int height, int width, int channels,
                          const float* in, float* out);
void ParallelLinear(WorkerPool* pool, int n, int k, const float* w, const float* b, const float* x,
                    float* y);

void ParallelLinearF16(WorkerPool* pool, int n, int k, const uint16_t* w, const float* b,
                       const float* x, float* y);

// f16 compute (kernels.h): the input rounded to half into `in_half`
// (Cin x pixels halves), then the FP16 NEON kernel where the CPU has it
// (aarch64, Cpu().fp16), split like ParallelConv; elsewhere the reference
// kernel on the calling thread (correct, not fast).
void ParallelConvF16(WorkerPool* pool, const ConvShape& s, const float* in, const uint16_t* weight,
                     const ConvEpilogue& e, uint16_t* in_half, float* out);
// int8: `scratch` holds fast::ConvInt8ScratchBytes(s) bytes.
void ParallelConvInt8(WorkerPool* pool, const ConvShape& s, const float* in, const int8_t* weight,
                      const float* w_scale, const ConvEpilogue& e, uint8_t* scratch, float* out);
// `x_scratch` holds k bytes; `unsigned_input`: x >= 0, quantized as uint8.
void ParallelLinearInt8(WorkerPool* pool, int n, int k, const int8_t* w, const float* w_scale,
                        const int32_t* row_sums, const float* b, const float* x,
                        bool unsigned_input, uint8_t* x_scratch, float* y);

}  // namespace hydra
