// uint8 x int8 GEMM with aarch64 SDOT: activations flipped to int8 (x ^ 0x80 = x - 128), 8-row x
// 8-column tiles of vdotq_laneq_s32 started at 128 * row sum, so the sums come out exact.
#if defined(__aarch64__)
#include <arm_neon.h>

#include <algorithm>
#include <cstring>

#include "kernels/fast/gemm_u8s8.h"

namespace hydra::fast {
namespace {

constexpr int kMr = 8;  // rows per tile
constexpr int kNr = 8;  // columns per tile: two int32x4 accumulators per row

__attribute__((target("arch=armv8.2-a+dotprod"), always_inline)) inline int32_t RowSum(
    int k, const int8_t* r) {
  int32x4_t s = vdupq_n_s32(0);
  int j = 0;
  for (; j + 16 <= k; j += 16) s = vdotq_s32(s, vld1q_s8(r + j), vdupq_n_s8(1));
  int32_t sum = vaddvq_s32(s);
  for (; j < k; ++j) sum += r[j];
  return sum;
}

// Columns 4v..4v+3 of the tile at depth group q, as int8 (x - 128).
__attribute__((target("arch=armv8.2-a+dotprod"), always_inline)) inline int8x16_t LoadB(
    const uint8_t* panel, int q, int v) {
  const uint8x16_t x = vld1q_u8(panel + (static_cast<size_t>(q) * kU8Panel + 4 * v) * 4);
  return vreinterpretq_s8_u8(veorq_u8(x, vdupq_n_u8(0x80)));
}

// One depth group: lane L of each row's A register against both B registers.
template <int L, int MR>
__attribute__((target("arch=armv8.2-a+dotprod"), always_inline)) inline void DotStep(
    int32x4_t (&acc)[MR][2], const int8x16_t (&av)[MR], int8x16_t b0, int8x16_t b1) {
  for (int r = 0; r < MR; ++r) {
    acc[r][0] = vdotq_laneq_s32(acc[r][0], b0, av[r], L);
    acc[r][1] = vdotq_laneq_s32(acc[r][1], b1, av[r], L);
  }
}

template <int MR>
__attribute__((target("arch=armv8.2-a+dotprod"), always_inline)) inline void DotTile(
    int i, int kq, int k, const int8_t* a, const uint8_t* panel, const int32_t* offset, int col,
    int cols, int n, const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  int32x4_t acc[MR][2];
  for (int r = 0; r < MR; ++r) acc[r][0] = acc[r][1] = vdupq_n_s32(offset[r]);
  int8x16_t av[MR];
  int q = 0;
  for (; q + 4 <= kq; q += 4) {  // 16 depth bytes of each A row, one lane per group
    for (int r = 0; r < MR; ++r) av[r] = vld1q_s8(a + static_cast<size_t>(i + r) * k + 4 * q);
    DotStep<0>(acc, av, LoadB(panel, q, 0), LoadB(panel, q, 1));
    DotStep<1>(acc, av, LoadB(panel, q + 1, 0), LoadB(panel, q + 1, 1));
    DotStep<2>(acc, av, LoadB(panel, q + 2, 0), LoadB(panel, q + 2, 1));
    DotStep<3>(acc, av, LoadB(panel, q + 3, 0), LoadB(panel, q + 3, 1));
  }
  for (; q < kq; ++q) {
    for (int r = 0; r < MR; ++r) {
      int32_t a4;
      std::memcpy(&a4, a + static_cast<size_t>(i + r) * k + 4 * q, 4);
      av[r] = vreinterpretq_s8_s32(vdupq_n_s32(a4));
    }
    DotStep<0>(acc, av, LoadB(panel, q, 0), LoadB(panel, q, 1));
  }
  // Epilogue: float, scale, bias, residual, ReLU; a partial vector goes through the shared one.
  for (int r = 0; r < MR; ++r) {
    const int row = i + r;
    const float32x4_t scale = vdupq_n_f32(w_scale[row] * x_scale);
    const float32x4_t bias = vdupq_n_f32(e.bias ? e.bias[row] : 0.f);
    for (int v = 0; v < 2 && 4 * v < cols; ++v) {
      if (cols - 4 * v < 4) {
        int32_t lanes[4];
        vst1q_s32(lanes, acc[r][v]);
        FinishU8S8Row(row, col + 4 * v, cols - 4 * v, n, lanes, w_scale, x_scale, e, c);
        continue;
      }
      const size_t base = static_cast<size_t>(row) * n + col + 4 * v;
      float32x4_t x = vfmaq_f32(bias, vcvtq_f32_s32(acc[r][v]), scale);
      if (e.residual) x = vaddq_f32(x, vld1q_f32(e.residual + base));
      if (e.relu) x = vmaxq_f32(x, vdupq_n_f32(0.f));
      vst1q_f32(c + base, x);
    }
  }
}

// Rows [i, i + MR) against one panel, tile by tile.
template <int MR>
__attribute__((target("arch=armv8.2-a+dotprod"), always_inline)) inline void DotRows(
    int i, int kq, int k, const int8_t* a, const uint8_t* panel, int col, int cols, int n,
    const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  int32_t offset[MR];  // sum w * x = sum w * (x - 128) + 128 * sum w
  for (int r = 0; r < MR; ++r) offset[r] = 128 * RowSum(k, a + static_cast<size_t>(i + r) * k);
  for (int j = 0; j < cols; j += kNr)
    DotTile<MR>(i, kq, k, a, panel + j * 4, offset, col + j, std::min(kNr, cols - j), n, w_scale,
                x_scale, e, c);
}

}  // namespace

__attribute__((target("arch=armv8.2-a+dotprod"))) void GemmU8S8Dot(
    int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a, const uint8_t* b,
    const float* w_scale, float x_scale, const ConvEpilogue& e, float* c) {
  const int kq = k / 4;
  for (int p = panel0; p < panel1; ++p) {
    const uint8_t* panel = b + static_cast<size_t>(p) * kq * kU8Panel * 4;
    const int col = p * kU8Panel, cols = std::min(kU8Panel, n - col);
    int i = row0;
    for (; i + kMr <= row1; i += kMr)
      DotRows<kMr>(i, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
    for (; i + 4 <= row1; i += 4)
      DotRows<4>(i, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
    for (; i < row1; ++i) DotRows<1>(i, kq, k, a, panel, col, cols, n, w_scale, x_scale, e, c);
  }
}

}  // namespace hydra::fast
#endif
