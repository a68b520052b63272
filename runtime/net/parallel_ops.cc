#include "net/parallel_ops.h"

#include <algorithm>

#include "kernels/fast/cpu_features.h"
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

struct ConvJob {
  const ConvShape* s;
  const float *in, *weight;
  const ConvEpilogue* e;
  float* out;
};

struct ConvF16Job {
  const ConvShape* s;
  const float* in;
  const uint16_t* weight;
  const ConvEpilogue* e;
  uint16_t* in_half;
  float* out;
};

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

struct WinogradJob {
  const ConvShape* s;
  const float *in, *u;
  const ConvEpilogue* e;
  float *scratch, *out;
};

struct MaxPoolJob {
  int height, width, channels, rows;
  const float* in;
  float* out;
};

struct LinearJob {
  int n, k;
  const float *w, *b, *x;
  float* y;
};

struct LinearF16Job {
  int n, k;
  const uint16_t* w;
  const float *b, *x;
  float* y;
};

constexpr int kMaxWorkers = 64;

struct ConvInt8Job {
  const ConvShape* s;
  const float* in;
  const int8_t* weight;
  const float* w_scale;
  const ConvEpilogue* e;
  fast::Int8Scratch parts;
  size_t input;
  float x_scale;
  float partial_max[kMaxWorkers];
  float* out;
};

struct LinearInt8Job {
  int n, k;
  const int8_t* w;
  const float *w_scale, *b;
  const int32_t* row_sums;
  const uint8_t* x;
  int zero_point;
  float x_scale;
  float* y;
};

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

void ParallelConv(WorkerPool* pool, const ConvShape& s, const float* in, const float* weight,
                  const ConvEpilogue& e, float* out) {
  ConvJob job{&s, in, weight, &e, out};
  pool->Run(
      [](void* ctx, int i, int n) {
        const ConvJob& j = *static_cast<ConvJob*>(ctx);
        int p0, p1, b0, b1;
        ConvPart(*j.s, i, n, &p0, &p1, &b0, &b1);
        fast::Conv2dRange(*j.s, j.in, j.weight, *j.e, p0, p1, b0, b1, j.out);
      },
      &job);
}

void ParallelConvWinograd(WorkerPool* pool, const ConvShape& s, const float* in, const float* u,
                          const ConvEpilogue& e, float* scratch, float* out) {
  WinogradJob job{&s, in, u, &e, scratch, out};
  pool->Run(
      [](void* ctx, int i, int n) {
        const auto& j = *static_cast<WinogradJob*>(ctx);
        int t0, t1, b0, b1;
        ConvPart(fast::WinogradTiles(*j.s), j.s->out_channels / kConvBlock, i, n, &t0, &t1, &b0,
                 &b1);
        fast::Conv2dWinogradRange(*j.s, j.in, j.u, *j.e, t0, t1, b0, b1,
                                  j.scratch + fast::WinogradScratchFloats(*j.s) * i, j.out);
      },
      &job);
}

void ParallelConvF16(WorkerPool* pool, const ConvShape& s, const float* in, const uint16_t* weight,
                     const ConvEpilogue& e, uint16_t* in_half, float* out) {
  ConvF16Job job{&s, in, weight, &e, in_half, out};
  pool->Run(
      [](void* ctx, int i, int n) {
        const auto& j = *static_cast<ConvF16Job*>(ctx);
        int v0, v1;  // 64-value cuts: each worker writes its own cache lines
        SplitRange(static_cast<int>(j.s->in_channels * j.s->in_pixels()), 64, i, n, &v0, &v1);
        ref::RoundToHalf(v1 - v0, j.in + v0, j.in_half + v0);
      },
      &job);
#if defined(__aarch64__)
  if (fast::Cpu().fp16) {
    pool->Run(
        [](void* ctx, int i, int n) {
          const auto& j = *static_cast<ConvF16Job*>(ctx);
          int p0, p1, b0, b1;
          ConvPart(*j.s, i, n, &p0, &p1, &b0, &b1);
          fast::Conv2dF16Range(*j.s, j.in_half, j.weight, *j.e, p0, p1, b0, b1, j.out);
        },
        &job);
    return;
  }
#endif
  ref::Conv2dF16(s, in_half, weight, e, out);  // no FP16 arithmetic here
}

void ParallelMaxPool3x3s2(WorkerPool* pool, int images, int height, int width, int channels,
                          const float* in, float* out) {
  MaxPoolJob job{height, width, channels, images * ((height - 1) / 2 + 1), in, out};
  pool->Run(
      [](void* ctx, int i, int n) {
        const auto& j = *static_cast<MaxPoolJob*>(ctx);
        int r0, r1;
        SplitRange(j.rows, 1, i, n, &r0, &r1);
        fast::MaxPool3x3s2Rows(j.height, j.width, j.channels, r0, r1, j.in, j.out);
      },
      &job);
}

void ParallelLinear(WorkerPool* pool, int n, int k, const float* w, const float* b, const float* x,
                    float* y) {
  LinearJob job{n, k, w, b, x, y};
  pool->Run(
      [](void* ctx, int i, int count) {
        const LinearJob& j = *static_cast<LinearJob*>(ctx);
        int r0, r1;
        SplitRange(j.n, kLinearRowBlock, i, count, &r0, &r1);
        fast::LinearRows(r0, r1, j.k, j.w, j.b, j.x, j.y);
      },
      &job);
}

void ParallelLinearF16(WorkerPool* pool, int n, int k, const uint16_t* w, const float* b,
                       const float* x, float* y) {
  LinearF16Job job{n, k, w, b, x, y};
  pool->Run(
      [](void* ctx, int i, int count) {
        const auto& j = *static_cast<LinearF16Job*>(ctx);
        int r0, r1;
        SplitRange(j.n, kLinearRowBlock, i, count, &r0, &r1);
        fast::LinearF16Rows(r0, r1, j.k, j.w, j.b, j.x, j.y);
      },
      &job);
}

void ParallelConvInt8(WorkerPool* pool, const ConvShape& s, const float* in, const int8_t* weight,
                      const float* w_scale, const ConvEpilogue& e, uint8_t* scratch, float* out) {
  ConvInt8Job job{
      &s,  in, weight, w_scale, &e, fast::Int8Scratch(s, scratch), s.in_channels * s.in_pixels(),
      0.f, {}, out};
  // Per-tensor scale: partial maxima per worker, combined in a fixed order.
  pool->Run(
      [](void* ctx, int i, int n) {
        auto& j = *static_cast<ConvInt8Job*>(ctx);
        int b0, b1;
        SplitRange(static_cast<int>(j.input), 1, i, n, &b0, &b1);
        j.partial_max[i] = MaxOf(b1 - b0, j.in + b0);
      },
      &job);
  float m = 0.f;
  for (int i = 0; i < pool->workers(); ++i) m = std::max(m, job.partial_max[i]);
  job.x_scale = U8ScaleOfMax(m);  // == U8Scale of the whole tensor
  pool->Run(
      [](void* ctx, int i, int n) {
        auto& j = *static_cast<ConvInt8Job*>(ctx);
        // Pixel ranges cut at multiples of 64 keep each worker's bytes on its own cache lines.
        int p0, p1;
        SplitRange(static_cast<int>(j.s->in_pixels()), 64, i, n, &p0, &p1);
        fast::QuantizeToPixelMajor(*j.s, j.in, j.x_scale, p0, p1, j.parts.in_q);
      },
      &job);
  const int panels = fast::GemmPanels(s.out_columns());
  if (panels >= kPanelsPerWorker * pool->workers()) {
    // Each worker packs its own column panels and multiplies them at once.
    pool->Run(
        [](void* ctx, int i, int n) {
          auto& j = *static_cast<ConvInt8Job*>(ctx);
          int p0, p1;
          SplitRange(fast::GemmPanels(j.s->out_columns()), 1, i, n, &p0, &p1);
          fast::Im2colGemmU8S8Panels(*j.s, j.parts.in_q, p0, p1, j.weight, j.w_scale, j.x_scale,
                                     BiasOnly(*j.e), j.parts.packed, j.parts.product);
        },
        &job);
  } else {
    // Few columns: pack them all, then split the weight rows.
    pool->Run(
        [](void* ctx, int i, int n) {
          auto& j = *static_cast<ConvInt8Job*>(ctx);
          int j0, j1;  // 16-column blocks: whole cache lines of the packed panels
          SplitRange(j.s->out_columns(), 16, i, n, &j0, &j1);
          fast::Im2colU8Columns(*j.s, j.parts.in_q, j0, j1, j.parts.packed);
        },
        &job);
    pool->Run(
        [](void* ctx, int i, int n) {
          auto& j = *static_cast<ConvInt8Job*>(ctx);
          int r0, r1;
          SplitRange(j.s->out_channels, kInt8RowBlock, i, n, &r0, &r1);
          const int columns = j.s->out_columns();
          fast::GemmU8S8Panels(r0, r1, 0, fast::GemmPanels(columns), columns, j.s->int8_patch(),
                               j.weight, j.parts.packed, j.w_scale, j.x_scale, BiasOnly(*j.e),
                               j.parts.product);
        },
        &job);
  }
  pool->Run(
      [](void* ctx, int i, int n) {
        auto& j = *static_cast<ConvInt8Job*>(ctx);
        int p0, p1;
        SplitRange(j.s->out_columns(), 16, i, n, &p0, &p1);
        fast::TransposeToNhwc(j.s->out_channels, j.s->out_columns(), j.parts.product, *j.e, p0, p1,
                              j.out);
      },
      &job);
}

void ParallelLinearInt8(WorkerPool* pool, int n, int k, const int8_t* w, const float* w_scale,
                        const int32_t* row_sums, const float* b, const float* x,
                        bool unsigned_input, uint8_t* x_scratch, float* y) {
  float x_scale;
  int zero_point;
  if (unsigned_input) {
    x_scale = U8Scale(k, x);
    QuantizeU8(k, x, x_scale, x_scratch);
    zero_point = 0;
  } else {
    x_scale = S8Scale(k, x);
    QuantizeS8Biased(k, x, x_scale, x_scratch);
    zero_point = 128;
  }
  LinearInt8Job job{n, k, w, w_scale, b, row_sums, x_scratch, zero_point, x_scale, y};
  pool->Run(
      [](void* ctx, int i, int count) {
        const auto& j = *static_cast<LinearInt8Job*>(ctx);
        int r0, r1;
        SplitRange(j.n, kLinearRowBlock, i, count, &r0, &r1);
        fast::LinearInt8Rows(r0, r1, j.k, j.w, j.w_scale, j.row_sums, j.x, j.zero_point, j.x_scale,
                             j.b, j.y);
      },
      &job);
}

}  // namespace hydra
