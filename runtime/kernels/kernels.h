// Kernel signatures. Every op has a reference version (hydra::ref, plain
// loops, one op per file under reference/) and, where speed matters, a fast
// version (hydra::fast) that tests hold to the reference on odd shapes.
// Feature maps are dense float32 NHWC: [batch][H][W][C], channels fastest
// (batch = images of a shared trunk, run in one pass); other weights
// row-major.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hydra {

struct ConvShape {
  int in_channels, in_height, in_width;
  int out_channels, kernel, stride, pad;
  int batch = 1;
  int out_height() const { return (in_height + 2 * pad - kernel) / stride + 1; }
  int out_width() const { return (in_width + 2 * pad - kernel) / stride + 1; }
  int patch() const { return in_channels * kernel * kernel; }             // GEMM depth
  int out_columns() const { return batch * out_height() * out_width(); }  // output pixels
  size_t in_pixels() const { return static_cast<size_t>(batch) * in_height * in_width; }
  // int8 convs: input channels padded with zeros to a multiple of 4 (whole
  // 4-byte groups), and the GEMM depth over them.
  int int8_channels() const { return (in_channels + 3) / 4 * 4; }
  int int8_patch() const { return int8_channels() * kernel * kernel; }
};

// fp32 conv weights are blocked by 16 output channels, input channel next:
// [Cout / 16][k][k][Cin][16], a [Cout / 16, k, k, Cin * 16] tensor (element (o, i, ky, kx) of the
// [Cout, Cin, k, k] tensor at (((o / 16 * k + ky) * k + kx) * Cin + i) * 16 + o % 16), so the 16
// weights one input value meets are one contiguous vector. Cout must be a multiple of 16 (every
// ResNet-18 conv is).
constexpr int kConvBlock = 16;
inline size_t ConvWeightIndex(const ConvShape& s, int o, int i, int ky, int kx) {
  const int k = s.kernel;
  return ((static_cast<size_t>(o / kConvBlock) * k + ky) * k * s.in_channels +
          static_cast<size_t>(kx) * s.in_channels + i) *
             kConvBlock +
         o % kConvBlock;
}

// out = act(conv(in, weight) + bias [+ residual]). The residual has the
// output's layout.
struct ConvEpilogue {
  const float* bias = nullptr;      // [Cout]
  const float* residual = nullptr;  // [batch, OH, OW, Cout] or nullptr
  bool relu = false;
};

// f16 compute conv (fast::Conv2dF16Range is the aarch64 FP16 version):
//  - the weights are IEEE halves in the fp32 blocked layout above;
//  - the input map is rounded to half first (RoundToHalf, ties to even);
//  - each output (pixel, channel) is, per kernel row ky in order, the k * Cin
//    contiguous NHWC values of that row (padding taps 0) times their weights,
//    accumulated in half precision by fused multiply-adds (one rounding each,
//    FmaHalf in half.h) in chunks of kF16ConvChunk values from the row's
//    start, each chunk starting from 0; each chunk's half sum is added into an
//    f32 accumulator (from 0), in order;
//  - then + bias [+ residual] [ReLU] in f32; the output is f32 NHWC.
// Half accumulation is what runs at twice the f32 rate on FP16 NEON; the f32
// chunk sums keep the rounding error from growing with the depth. Measured on
// the sensitive fixtures (README), all convs f16: robomimic_gmm action 5.3e-3,
// every GMM component kept; authors_real (10 ticks) action 3.7e-3, waypoint
// 1.8e-2, every mode kept. The same half inputs and weights summed in f32:
// action 2.9e-3 and 1.8e-3, waypoint 6.1e-3. Inputs and products must stay within half
// range (|x| < 65520), like any half kernel.
// The reference runs on any CPU; where the CPU has no FP16 arithmetic (every
// x86 here) the runtime runs it for f16 convs too: correct, not fast.
constexpr int kF16ConvChunk = 32;

namespace ref {

// `weight` in the blocked layout above.
void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* out);
void MaxPool2d(int images, int height, int width, int channels, int kernel, int stride, int pad,
               const float* in, float* out);
// 1x1 conv of one [H][W][C] image to K maps, softmax(. / temperature) over
// H*W, expected (x, y) on linspace(-1, 1) grids; out[2k] = x_k,
// out[2k + 1] = y_k. `weight` is [K, C].
void SpatialSoftmax(int channels, int height, int width, int keypoints, float temperature,
                    const float* in, const float* weight, const float* bias, float* out);
// y[n] = sum_k w[n, k] x[k] + b[n]; b may be nullptr.
void Linear(int n, int k, const float* w, const float* b, const float* x, float* y);
// One LSTM cell on gates = W [x; h] + b (PyTorch gate order i, f, g, o);
// h and c are updated in place. `gates` is scratch of 4 * hidden floats.
void LstmCell(int hidden, const float* gates, float* h, float* c);
void Relu(int n, float* x);
void Tanh(int n, float* x);

// int8 weights (per output row scale `w_scale`), activations quantized per
// tensor at run time (kernels/quantize.h): conv inputs as uint8 (they follow
// a ReLU), linear inputs as symmetric int8. Integer dot products, then
// out = acc * (w_scale[row] * x_scale) + bias, then the epilogue. int8 conv
// weights are [Cout, k, k, int8_channels()] (input channel fastest, zero
// padding channels past Cin).
void Conv2dInt8(const ConvShape& s, const float* in, const int8_t* weight, const float* w_scale,
                const ConvEpilogue& e, float* out);
// The f16 compute conv (above): the input rounded to half, then the conv.
void RoundToHalf(size_t n, const float* in, uint16_t* out);
// `in` is the input already rounded to half ([batch][H][W][Cin] halves).
void Conv2dF16(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
               const ConvEpilogue& e, float* out);
// f16 weights (IEEE half bit patterns), fp32 everything else.
void LinearF16(int n, int k, const uint16_t* w, const float* b, const float* x, float* y);
// `unsigned_input`: x >= 0 (it follows a ReLU), quantized as uint8.
void LinearInt8(int n, int k, const int8_t* w, const float* w_scale, const float* b, const float* x,
                bool unsigned_input, float* y);

}  // namespace ref

namespace fast {

// Direct conv (no im2col): tiles of output pixels x output-channel vectors
// accumulated in registers over the taps and input channels, on the
// machine's vector width. Output pixels [p0, p1) (over batch x OH x OW) x
// channel blocks [block0, block1) of 16; every output element is the same
// dot product (taps in (ky, kx) order, channels innermost) whatever the
// ranges, so any split gives bitwise the same output. k * Cin <= 1536 (a
// 3x3 conv over 512 channels).
constexpr int kDirectConvMaxRow = 3 * 512;
void Conv2dRange(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
                 int p0, int p1, int block0, int block1, float* out);
// The whole conv on one thread.
void Conv2d(const ConvShape& s, const float* in, const float* weight, const ConvEpilogue& e,
            float* out);

// Winograd F(2x2, 3x3) for 3x3 / 1 / pad 1 fp32 convs: each 2x2 output tile
// from its 4x4 input tile, 16 multiply-adds per tile and channel pair instead
// of 36. Not bitwise Conv2d: the transforms round differently (tests bound
// it against ref::Conv2d). Tiles run over batch x ceil(OH/2) x ceil(OW/2).
// WinogradSuits: Cin a multiple of 16 (whole vectors), the transformed weights at most
// kWinogradMaxWeightPairs (Cin x Cout) pairs (layer4's 512 x 512 would add 12 MB per conv), and at
// most 25% of the tiles' outputs past the map's edge.
constexpr long long kWinogradMaxWeightPairs = 256 * 256;
constexpr int kWinogradChunkTiles = 42;  // tiles transformed and multiplied per pass
bool WinogradSuits(const ConvShape& s);
int WinogradTiles(const ConvShape& s);
// The transformed weights: per transform position xi (16), a 1x1 conv weight
// in the blocked layout, [16][Cout / 16][Cin][16]; from the blocked 3x3 one.
size_t WinogradWeightFloats(const ConvShape& s);
void WinogradWeights(const ConvShape& s, const float* weight, float* u);
// One worker's scratch (the transformed input and products of one chunk).
size_t WinogradScratchFloats(const ConvShape& s);
// Tiles [tile0, tile1) x output channel blocks [block0, block1); every output
// is computed the same way whatever the ranges, so any split is bitwise the
// whole.
void Conv2dWinogradRange(const ConvShape& s, const float* in, const float* u, const ConvEpilogue& e,
                         int tile0, int tile1, int block0, int block1, float* scratch, float* out);

void Linear(int n, int k, const float* w, const float* b, const float* x, float* y);
// Rows [row0, row1) of Linear; row0 a multiple of 4 keeps every split bitwise
// identical to the whole.
void LinearRows(int row0, int row1, int k, const float* w, const float* b, const float* x,
                float* y);

// ref::MaxPool2d with kernel 3, stride 2, pad 1, output rows [row0, row1)
// (over images x OH).
void MaxPool3x3s2Rows(int height, int width, int channels, int row0, int row1, const float* in,
                      float* out);
// ref::SpatialSoftmax with the keypoint conv computed once into `logits`
// (keypoints * height * width floats).
void SpatialSoftmax(int channels, int height, int width, int keypoints, float temperature,
                    const float* in, const float* weight, const float* bias, float* logits,
                    float* out);

// ref::Conv2dF16 on aarch64 with FP16 arithmetic (Cpu().fp16), bitwise: a
// tile of 8 output pixels x one 16-channel block (two 8-half vectors)
// accumulates each chunk in registers with by-element half FMAs, then flushes
// it into f32 sums. Ranges and split as in Conv2dRange; every split gives
// bitwise the same output. Compiled for aarch64 only.
void Conv2dF16Range(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
                    const ConvEpilogue& e, int p0, int p1, int block0, int block1, float* out);

// Rows [row0, row1) of ref::LinearF16 (same products, fixed order per row).
void LinearF16Rows(int row0, int row1, int k, const uint16_t* w, const float* b, const float* x,
                   float* y);

// int8 conv (same arithmetic as ref::Conv2dInt8): the NHWC input is
// quantized to uint8 [batch][H][W][C4] (C4 = int8_channels(), the padding
// channels 0), im2col'd with depth order (ky, kx, c) into panels of 32
// columns x 4 depth bytes (VNNI order: byte t of column j at
// ((p * K/4 + q) * 32 + j % 32) * 4 + t for depth 4q + t, p = j / 32,
// K = int8_patch()), then multiplied with AVX-512 VNNI (else AVX2) or aarch64
// SDOT where present, into a channel-major [Cout][pixels] product that
// TransposeToNhwc turns into the output.
constexpr int kGemmPanel = 32;
inline int GemmPanels(int n) { return (n + kGemmPanel - 1) / kGemmPanel; }
size_t ConvInt8ScratchBytes(const ConvShape& s);
// The int8 conv's scratch: the channel-major product (Cout x pixels
// floats), the quantized input, then the packed panels.
struct Int8Scratch {
  static size_t ProductBytes(const ConvShape& s) {
    return (sizeof(float) * s.out_channels * s.out_columns() + 63) / 64 * 64;
  }
  Int8Scratch(const ConvShape& s, uint8_t* scratch);
  float* product;
  uint8_t *in_q, *packed;
};
// Pixels [p0, p1) (over batch x H x W) of the float input into the uint8 copy.
void QuantizeToPixelMajor(const ConvShape& s, const float* in, float x_scale, size_t p0, size_t p1,
                          uint8_t* in_q);
// Pixels [p0, p1) of out[p][c] = act(chw[c][p] + residual[p][c]) for the
// `channels` x `pixels` matrix `chw` (e.bias is not used: it is in chw).
void TransposeToNhwc(int channels, int pixels, const float* chw, const ConvEpilogue& e, int p0,
                     int p1, float* out);
// Output columns [j0, j1) of the packed im2col matrix from the uint8 input.
void Im2colU8Columns(const ConvShape& s, const uint8_t* in_q, int j0, int j1, uint8_t* packed);
// Output rows [row0, row1) x column panels [panel0, panel1) of the GEMM
// C[M, N] = A[M, K] B[K, N] (A = int8 weights, B = packed uint8 input).
void GemmU8S8Panels(int row0, int row1, int panel0, int panel1, int n, int k, const int8_t* a,
                    const uint8_t* b_packed, const float* w_scale, float x_scale,
                    const ConvEpilogue& e, float* c);
// Column panels [panel0, panel1) of the conv, each im2col'd and at once
// multiplied by every weight row while it is still in cache.
void Im2colGemmU8S8Panels(const ConvShape& s, const uint8_t* in_q, int panel0, int panel1,
                          const int8_t* weight, const float* w_scale, float x_scale,
                          const ConvEpilogue& e, uint8_t* packed, float* out);
// Whole int8 conv on one thread; scratch of ConvInt8ScratchBytes(s) bytes.
void Conv2dInt8(const ConvShape& s, const float* in, const int8_t* weight, const float* w_scale,
                const ConvEpilogue& e, uint8_t* scratch, float* out);
// Rows [row0, row1) of an int8 GEMV. x_u8 = quantized x + zero_point
// (128 for signed int8 activations, 0 for uint8 ones); row_sums[i] = sum of
// row i of w. y = (w . x_u8 - zero_point * row_sums) * w_scale * x_scale + b.
void LinearInt8Rows(int row0, int row1, int k, const int8_t* w, const float* w_scale,
                    const int32_t* row_sums, const uint8_t* x_u8, int zero_point, float x_scale,
                    const float* b, float* y);

}  // namespace fast

}  // namespace hydra
