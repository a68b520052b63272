// The fast kernels split across a WorkerPool (ParallelFor). Splits are
// static and aligned to the kernels' row blocks, so outputs are bitwise
// identical for any worker count. Each takes the kernel table it runs from.
#pragma once

#include <cstddef>
#include <cstdint>

#include "kernels/conv_shape.h"
#include "kernels/kernel_table.h"
#include "util/worker_pool.h"

namespace hydra {

// [begin, end) of part `index` of `count` over `total` items, cut at
// multiples of `align`.
void SplitRange(int total, int align, int index, int count, int* begin, int* end);

// f32 direct conv on blocked weights.
void ParallelConv(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                  const float* weight, const ConvEpilogue& e, float* out);
// Winograd with transformed weights `u`; `scratch` holds
// fast::WinogradScratchFloats(s) floats per worker.
void ParallelConvWinograd(WorkerPool* pool, const KernelTable& k, const ConvShape& s,
                          const float* in, const float* u, const ConvEpilogue& e, float* scratch,
                          float* out);
void ParallelMaxPool3x3s2(WorkerPool* pool, const KernelTable& k, int images, int height, int width,
                          int channels, const float* in, float* out);
void ParallelLinear(WorkerPool* pool, const KernelTable& k, int n, int k_cols, const float* w,
                    const float* b, const float* x, float* y);
void ParallelLinearF16(WorkerPool* pool, const KernelTable& k, int n, int k_cols, const uint16_t* w,
                       const float* b, const float* x, float* y);
// f16 compute on blocked half weights with the table's conv_f16 (the FP16
// kernel): the input rounded to half into `in_half` (Cin x pixels halves),
// then the conv split like ParallelConv.
void ParallelConvF16(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                     const uint16_t* weight, const ConvEpilogue& e, uint16_t* in_half, float* out);
// bf16 compute on the table's bf16_layout weights with its conv_bf16: the
// input rounded to bf16 into `in_bf16`, then split like ParallelConv.
void ParallelConvBf16(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                      const uint16_t* weight, const ConvEpilogue& e, uint16_t* in_bf16, float* out);
// int8 on packed weights: `scratch` holds fast::ConvInt8ScratchBytes(s) bytes.
void ParallelConvInt8(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                      const int8_t* weight, const float* w_scale, const ConvEpilogue& e,
                      uint8_t* scratch, float* out);
// int8 with `conv` (the table's conv_int8_direct or conv_int8_direct7) on
// PackConvInt8Quads weights: the input quantized into `in_q`
// (int8_channels() x pixels bytes), then split like ParallelConv.
void ParallelConvInt8Direct(WorkerPool* pool, const KernelTable& k, ConvInt8RangeFn conv,
                            const ConvShape& s, const float* in, const int8_t* weight,
                            const float* w_scale, const ConvEpilogue& e, uint8_t* in_q, float* out);
// int16 of a camera's pixels (kernels/conv2d_int16.h) on PackConvRowPairs
// weights with the table's conv_int16: the input quantized at `x_scale` into
// `in_q` (Cin x pixels int16), then split like ParallelConv.
void ParallelConvInt16(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                       const int16_t* weight, const float* w_scale, float x_scale,
                       const ConvEpilogue& e, int16_t* in_q, float* out);
// `x_scratch` holds k_cols bytes; `unsigned_input`: x >= 0, quantized as uint8.
void ParallelLinearInt8(WorkerPool* pool, const KernelTable& k, int n, int k_cols, const int8_t* w,
                        const float* w_scale, const int32_t* row_sums, const float* b,
                        const float* x, bool unsigned_input, uint8_t* x_scratch, float* y);

}  // namespace hydra
