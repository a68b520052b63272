#include "net/parallel_ops.h"

namespace hydra {
namespace {

constexpr int kGemmRowBlock = 6;  // the GEMM's tile height
constexpr int kLinearRowBlock = 4;

struct ConvJob {
  const ConvShape* s;
  const float *in, *weight;
  const ConvEpilogue* e;
  float *scratch, *out;
};

struct LinearJob {
  int n, k;
  const float *w, *b, *x;
  float* y;
};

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
                  const ConvEpilogue& e, float* scratch, float* out) {
  ConvJob job{&s, in, weight, &e, scratch, out};
  pool->Run(
      [](void* ctx, int i, int n) {
        const ConvJob& j = *static_cast<ConvJob*>(ctx);
        const int cols = j.s->out_columns();
        float* row = j.scratch +
                     static_cast<size_t>(j.s->patch()) * fast::GemmPanels(cols) * fast::kGemmPanel +
                     static_cast<size_t>(i) * cols;
        int r0, r1;
        SplitRange(j.s->patch(), 1, i, n, &r0, &r1);
        fast::Im2colRows(*j.s, j.in, r0, r1, j.scratch, row);
      },
      &job);
  pool->Run(
      [](void* ctx, int i, int n) {
        const ConvJob& j = *static_cast<ConvJob*>(ctx);
        int r0, r1;
        SplitRange(j.s->out_channels, kGemmRowBlock, i, n, &r0, &r1);
        fast::GemmRows(r0, r1, j.s->out_columns(), j.s->patch(), j.weight, j.scratch, *j.e, j.out);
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

}  // namespace hydra
