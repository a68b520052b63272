#include "net/parallel_ops.h"

#include <algorithm>

#include "hydra/policy.h"
#include "kernels/conv2d.h"
#include "kernels/conv2d_bf16.h"
#include "kernels/conv2d_f16.h"
#include "kernels/conv2d_int16.h"
#include "kernels/conv2d_int8.h"
#include "kernels/maxpool2d.h"
#include "kernels/quantize.h"

namespace hydra {
namespace {

constexpr int kInt8RowBlock = 8;  // the int8 GEMM's
// Convs with this many column panels per worker split the GEMM by columns.
constexpr int kPanelsPerWorker = 4;
constexpr int kLinearRowBlock = 4;

// fp32 convs split their output pixels when each worker gets this many
// (whole tiles of every ISA's height), else their channel blocks (in pairs:
// the AVX-512 tile is two blocks wide).
constexpr int kPixelAlign = 24;
constexpr int kPixelsPerWorker = 2 * kPixelAlign;
// Small maps with many channels (layer4 at 216x288: 126 pixels, 9.4 MB of
// weights) split their channel blocks whatever the pixel count, so each
// worker streams only its own half of the weights and keeps whole tiles.
constexpr int kChannelSplitPixels = 256;

// A step's workers are its threads (PolicyOptions::threads).
constexpr int kMaxWorkers = 64;
static_assert(kMaxWorkers >= kMaxThreads, "partial_max needs a slot per thread of a step");

// Worker i of n's output pixels (or Winograd tiles) [p0, p1) x channel
// blocks [b0, b1) of a conv with `pixels` outputs x `blocks` blocks.
void ConvPart(int pixels, int blocks, int i, int n, int* p0, int* p1, int* b0, int* b1) {
  *p0 = 0, *p1 = pixels, *b0 = 0, *b1 = blocks;
  if (pixels <= kChannelSplitPixels && blocks >= 2 * n)
    SplitRange(blocks, 2, i, n, b0, b1);
  else if (pixels >= kPixelsPerWorker * n)
    SplitRange(pixels, kPixelAlign, i, n, p0, p1);
  else
    SplitRange(blocks, 2, i, n, b0, b1);
}

// The same over a direct conv's output pixels.
void ConvPart(const ConvShape& s, int i, int n, int* p0, int* p1, int* b0, int* b1) {
  ConvPart(s.out_columns(), s.out_channels / kConvBlock, i, n, p0, p1, b0, b1);
}

// The GEMM's part of an int8 conv epilogue; the transpose adds the rest.
ConvEpilogue BiasOnly(const ConvEpilogue& e) {
  ConvEpilogue b;
  b.bias = e.bias;
  return b;
}

}  // namespace

void SplitRange(int total, int align, int index, int count, int* begin, int* end) {
  auto cut = [&](int i) {
    if (i >= count) return total;
    const long long at = static_cast<long long>(total) * i / count;
    return static_cast<int>(at / align * align);
  };
  *begin = cut(index);
  *end = cut(index + 1);
}

void ParallelConv(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                  const float* weight, const ConvEpilogue& e, float* out) {
  ParallelFor(pool, [&](int i, int n) {
    int p0, p1, b0, b1;
    ConvPart(s, i, n, &p0, &p1, &b0, &b1);
    fast::Conv2dRange(k, s, in, weight, e, p0, p1, b0, b1, out);
  });
}

void ParallelConvWinograd(WorkerPool* pool, const KernelTable& k, const ConvShape& s,
                          const float* in, const float* u, const ConvEpilogue& e, float* scratch,
                          float* out) {
  ParallelFor(pool, [&](int i, int n) {
    int t0, t1, b0, b1;
    ConvPart(fast::WinogradTiles(s), s.out_channels / kConvBlock, i, n, &t0, &t1, &b0, &b1);
    fast::Conv2dWinogradRange(k, s, in, u, e, t0, t1, b0, b1,
                              scratch + fast::WinogradScratchFloats(s) * i, out);
  });
}

namespace {

// The conv input converted by `convert(v0, v1)` (values [v0, v1) of it),
// then `conv(p0, p1, block0, block1)` split like ParallelConv.
template <typename Convert, typename Conv>
void ConvertedConv(WorkerPool* pool, const ConvShape& s, Convert convert, Conv conv) {
  ParallelFor(pool, [&](int i, int n) {
    int v0, v1;  // 64-value cuts: each worker writes its own cache lines
    SplitRange(static_cast<int>(s.in_channels * s.in_pixels()), 64, i, n, &v0, &v1);
    convert(v0, v1);
  });
  ParallelFor(pool, [&](int i, int n) {
    int p0, p1, b0, b1;
    ConvPart(s, i, n, &p0, &p1, &b0, &b1);
    conv(p0, p1, b0, b1);
  });
}

// The input rounded to 16 bits by `round`, then `conv`.
void RoundedConv(WorkerPool* pool, void (*round)(size_t, const float*, uint16_t*),
                 ConvF16RangeFn conv, const ConvShape& s, const float* in, const uint16_t* weight,
                 const ConvEpilogue& e, uint16_t* rounded, float* out) {
  ConvertedConv(
      pool, s, [&](int v0, int v1) { round(v1 - v0, in + v0, rounded + v0); },
      [&](int p0, int p1, int b0, int b1) { conv(s, rounded, weight, e, p0, p1, b0, b1, out); });
}

}  // namespace

void ParallelConvF16(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                     const uint16_t* weight, const ConvEpilogue& e, uint16_t* in_half, float* out) {
  RoundedConv(pool, fast::RoundToHalf, k.conv_f16, s, in, weight, e, in_half, out);
}

void ParallelConvBf16(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                      const uint16_t* weight, const ConvEpilogue& e, uint16_t* in_bf16,
                      float* out) {
  RoundedConv(pool, fast::RoundToBf16, k.conv_bf16, s, in, weight, e, in_bf16, out);
}

void ParallelMaxPool3x3s2(WorkerPool* pool, const KernelTable& k, int images, int height, int width,
                          int channels, const float* in, float* out) {
  const int rows = images * ((height - 1) / 2 + 1);
  ParallelFor(pool, [&](int i, int n) {
    int r0, r1;
    SplitRange(rows, 1, i, n, &r0, &r1);
    k.maxpool3x3s2(height, width, channels, r0, r1, in, out);
  });
}

void ParallelLinear(WorkerPool* pool, const KernelTable& k, int n, int k_cols, const float* w,
                    const float* b, const float* x, float* y) {
  ParallelFor(pool, [&](int i, int count) {
    int r0, r1;
    SplitRange(n, kLinearRowBlock, i, count, &r0, &r1);
    k.linear_f32(r0, r1, k_cols, w, b, x, y);
  });
}

void ParallelLinearF16(WorkerPool* pool, const KernelTable& k, int n, int k_cols, const uint16_t* w,
                       const float* b, const float* x, float* y) {
  ParallelFor(pool, [&](int i, int count) {
    int r0, r1;
    SplitRange(n, kLinearRowBlock, i, count, &r0, &r1);
    k.linear_f16(r0, r1, k_cols, w, b, x, y);
  });
}

namespace {

// The conv input quantized to pixel-major uint8 in `in_q`; returns its scale.
float QuantizeConvInput(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                        uint8_t* in_q) {
  const int input = static_cast<int>(s.in_channels * s.in_pixels());
  // Per-tensor scale: partial maxima per worker, combined in a fixed order.
  float partial_max[kMaxWorkers];
  ParallelFor(pool, [&](int i, int n) {
    int b0, b1;
    SplitRange(input, 1, i, n, &b0, &b1);
    partial_max[i] = MaxOf(b1 - b0, in + b0);
  });
  float m = 0.f;
  for (int i = 0; i < pool->workers(); ++i) m = std::max(m, partial_max[i]);
  const float x_scale = U8ScaleOfMax(m);  // == U8Scale of the whole tensor
  ParallelFor(pool, [&](int i, int n) {
    // Pixel ranges cut at multiples of 64 keep each worker's bytes on its own cache lines.
    int p0, p1;
    SplitRange(static_cast<int>(s.in_pixels()), 64, i, n, &p0, &p1);
    fast::QuantizeToPixelMajor(k, s, in, x_scale, p0, p1, in_q);
  });
  return x_scale;
}

}  // namespace

void ParallelConvInt8Direct(WorkerPool* pool, const KernelTable& k, ConvInt8RangeFn conv,
                            const ConvShape& s, const float* in, const int8_t* weight,
                            const float* w_scale, const ConvEpilogue& e, uint8_t* in_q,
                            float* out) {
  const float x_scale = QuantizeConvInput(pool, k, s, in, in_q);
  ParallelFor(pool, [&](int i, int n) {
    int p0, p1, b0, b1;
    ConvPart(s, i, n, &p0, &p1, &b0, &b1);
    conv(s, in_q, weight, w_scale, x_scale, e, p0, p1, b0, b1, out);
  });
}

void ParallelConvInt16(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                       const int16_t* weight, const float* w_scale, float x_scale,
                       const ConvEpilogue& e, int16_t* in_q, float* out) {
  ConvertedConv(
      pool, s,
      [&](int v0, int v1) { fast::QuantizePixels16(v1 - v0, in + v0, x_scale, in_q + v0); },
      [&](int p0, int p1, int b0, int b1) {
        k.conv_int16(s, in_q, weight, w_scale, x_scale, e, p0, p1, b0, b1, out);
      });
}

void ParallelConvInt8(WorkerPool* pool, const KernelTable& k, const ConvShape& s, const float* in,
                      const int8_t* weight, const float* w_scale, const ConvEpilogue& e,
                      uint8_t* scratch, float* out) {
  const fast::Int8Scratch parts(s, scratch);
  const float x_scale = QuantizeConvInput(pool, k, s, in, parts.in_q);
  const int columns = s.out_columns();
  const int panels = fast::GemmPanels(columns);
  if (panels >= kPanelsPerWorker * pool->workers()) {
    // Each worker packs its own column panels and multiplies them at once.
    ParallelFor(pool, [&](int i, int n) {
      int p0, p1;
      SplitRange(panels, 1, i, n, &p0, &p1);
      fast::Im2colGemmU8S8Panels(k, s, parts.in_q, p0, p1, weight, w_scale, x_scale, BiasOnly(e),
                                 parts.packed, parts.product);
    });
  } else {
    // Few columns: pack them all, then split the weight rows.
    ParallelFor(pool, [&](int i, int n) {
      int j0, j1;  // 16-column blocks: whole cache lines of the packed panels
      SplitRange(columns, 16, i, n, &j0, &j1);
      fast::Im2colU8Columns(k, s, parts.in_q, j0, j1, parts.packed);
    });
    ParallelFor(pool, [&](int i, int n) {
      int r0, r1;
      SplitRange(s.out_channels, kInt8RowBlock, i, n, &r0, &r1);
      k.gemm_u8s8(r0, r1, 0, panels, columns, s.int8_patch(), weight, parts.packed, w_scale,
                  x_scale, BiasOnly(e), parts.product);
    });
  }
  ParallelFor(pool, [&](int i, int n) {
    int p0, p1;
    SplitRange(columns, 16, i, n, &p0, &p1);
    fast::TransposeToNhwc(s.out_channels, columns, parts.product, e, p0, p1, out);
  });
}

void ParallelLinearInt8(WorkerPool* pool, const KernelTable& k, int n, int k_cols, const int8_t* w,
                        const float* w_scale, const int32_t* row_sums, const float* b,
                        const float* x, bool unsigned_input, uint8_t* x_scratch, float* y) {
  float x_scale;
  int zero_point;
  if (unsigned_input) {
    x_scale = U8Scale(k_cols, x);
    QuantizeU8(k_cols, x, x_scale, x_scratch);
    zero_point = 0;
  } else {
    x_scale = S8Scale(k_cols, x);
    QuantizeS8Biased(k_cols, x, x_scale, x_scratch);
    zero_point = 128;
  }
  ParallelFor(pool, [&](int i, int count) {
    int r0, r1;
    SplitRange(n, kLinearRowBlock, i, count, &r0, &r1);
    k.linear_int8(r0, r1, k_cols, w, w_scale, row_sums, x_scratch, zero_point, x_scale, b, y);
  });
}

}  // namespace hydra
