// The fast kernels' variants for one CPU level, one function pointer per
// kernel family member, resolved once at load: the policy picks the level
// from the CPU's features capped by HYDRA_CPU (an unknown value is an
// error), and every fast kernel takes the table it runs from. Each family's
// variants (one per instruction set) are compiled side by side and listed by
// its Init function (kernels/fast/*.cc); tests run every level the CPU has.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hydra/status.h"
#include "kernels/conv2d_bf16.h"
#include "kernels/conv_shape.h"

namespace hydra {

// The direct int8 conv's weight layout (kernels/packing/weight_packing.h):
// row quads for VPDPBUSD and VPMADDUBSW, row octets for USMMLA.
enum class Int8DirectLayout { kQuads, kOctets };
// The bf16 conv's: row pairs for VDPBF16PS, row quads for BFMMLA.
enum class Bf16Layout { kRowPairs, kRowQuads };

// x86-64: baseline < avx2 (AVX2 + FMA + F16C) < avx512 (F/BW/VL) < avx512vnni
// < avx512bf16 (+ AVX512_BF16); avxvnni (AVX2 + the 256-bit AVX-VNNI of Intel
// client CPUs) is a side branch above avx2: only CPUs with AVX-VNNI run it,
// whatever their rank, and no other level uses its instructions.
// aarch64: baseline < dotprod (SDOT/UDOT) < fp16 (FP16 arithmetic) < armv86
// (+ BF16 and I8MM, both mandatory from ARMv8.6-A: BFDOT/BFMMLA, USMMLA).
enum class CpuLevel {
  kBaseline,
  kAvx2,
  kAvx512,
  kAvx512Vnni,
  kDotprod,
  kFp16,
  kAvx512Bf16,
  kAvxVnni,
  kArmv86
};

const char* CpuLevelName(CpuLevel level);
// The levels of this architecture, lowest first.
const std::vector<CpuLevel>& ArchLevels();
// The best level this CPU runs (detected once).
CpuLevel DetectedCpuLevel();
// The CPU runs every instruction `level` uses.
bool CpuRuns(CpuLevel level);
// `cap` (the HYDRA_CPU value; null or empty: no cap) applied to the detected
// level. An unknown value is an error naming it and the accepted ones.
Status ResolveCpuLevel(const char* cap, CpuLevel* level);

// What a level offers (false on the other architecture's levels).
bool HasAvx2(CpuLevel level);
bool HasAvx512(CpuLevel level);
bool HasAvx512Vnni(CpuLevel level);
bool HasAvxVnni(CpuLevel level);  // only the avxvnni level itself
bool HasAvx512Bf16(CpuLevel level);
bool HasDotprod(CpuLevel level);
bool HasFp16(CpuLevel level);
bool HasArmv86(CpuLevel level);

using ConvRangeFn = void (*)(const ConvShape& s, const float* in, const float* weight,
                             const ConvEpilogue& e, int p0, int p1, int block0, int block1,
                             float* out);
using ConvF16RangeFn = void (*)(const ConvShape& s, const uint16_t* in, const uint16_t* weight,
                                const ConvEpilogue& e, int p0, int p1, int block0, int block1,
                                float* out);
using WinogradInputFn = void (*)(const ConvShape& s, const float* in, int tile0, int tile1,
                                 float* v);
using WinogradOutputFn = void (*)(const ConvShape& s, const float* m, const ConvEpilogue& e,
                                  int tile0, int tile1, int k0, int k1, float* out);
using GemmU8S8Fn = void (*)(int row0, int row1, int panel0, int panel1, int n, int k,
                            const int8_t* a, const uint8_t* b_packed, const float* w_scale,
                            float x_scale, const ConvEpilogue& e, float* c);
using Im2colU8Fn = void (*)(const ConvShape& s, const uint8_t* in_q, int j0, int j1,
                            uint8_t* packed);
using ConvInt8RangeFn = void (*)(const ConvShape& s, const uint8_t* in_q, const int8_t* weight,
                                 const float* w_scale, float x_scale, const ConvEpilogue& e, int p0,
                                 int p1, int block0, int block1, float* out);
using ConvInt16RangeFn = void (*)(const ConvShape& s, const int16_t* in_q, const int16_t* weight,
                                  const float* w_scale, float x_scale, const ConvEpilogue& e,
                                  int p0, int p1, int block0, int block1, float* out);
using QuantizePixelsFn = void (*)(int channels, int c4, const float* in, float inv, size_t p0,
                                  size_t p1, uint8_t* in_q);
using LinearRowsFn = void (*)(int row0, int row1, int k, const float* w, const float* b,
                              const float* x, float* y);
using LinearF16RowsFn = void (*)(int row0, int row1, int k, const uint16_t* w, const float* b,
                                 const float* x, float* y);
using LinearInt8RowsFn = void (*)(int row0, int row1, int k, const int8_t* w, const float* w_scale,
                                  const int32_t* row_sums, const uint8_t* x_u8, int zero_point,
                                  float x_scale, const float* b, float* y);
using SoftmaxLogitsFn = void (*)(int channels, int pixels, int keypoints, float temperature,
                                 const float* in, const float* weight, const float* bias,
                                 float* logits);
// ref::MaxPool2d with kernel 3, stride 2, pad 1, output rows [row0, row1)
// (over images x OH) of NHWC maps.
using MaxPoolRowsFn = void (*)(int height, int width, int channels, int row0, int row1,
                               const float* in, float* out);
using FmaChainsFn = float (*)(long iterations);

struct KernelTable {
  CpuLevel level = CpuLevel::kBaseline;
  // f32 direct conv: tap by tap over L1 weight slices (deep convs) or row
  // by row (the stem); same arithmetic per output.
  ConvRangeFn conv_taps = nullptr, conv_rows = nullptr;
  WinogradInputFn winograd_input = nullptr;
  WinogradOutputFn winograd_output = nullptr;
  // f16 compute conv; nullptr where the CPU has no FP16 arithmetic (the
  // reference kernel runs instead).
  ConvF16RangeFn conv_f16 = nullptr;
  // bf16 compute conv (VDPBF16PS at avx512bf16, BFMMLA at armv86); nullptr
  // elsewhere (the reference kernel runs instead). Same signature: bf16 bits
  // where f16 has halves. bf16_dot is its arithmetic, and the reference's;
  // bf16_layout its weights' packing.
  ConvF16RangeFn conv_bf16 = nullptr;
  Bf16Dot bf16_dot = Bf16Dot::kVdpbf16ps;
  Bf16Layout bf16_layout = Bf16Layout::kRowPairs;
  GemmU8S8Fn gemm_u8s8 = nullptr;
  // Direct NHWC int8 conv at avxvnni and avx512vnni and above (VPDPBUSD,
  // PackConvInt8Quads weights) and at armv86 (USMMLA, PackConvInt8Octets);
  // nullptr elsewhere (the im2col + gemm_u8s8 path runs instead).
  ConvInt8RangeFn conv_int8_direct = nullptr;
  Int8DirectLayout int8_direct_layout = Int8DirectLayout::kQuads;
  // The same for 7-bit weights (|w| <= 63, AVX2 VPMADDUBSW) where the CPU
  // has AVX2 and no int8 dot product (avx2, avx512); nullptr elsewhere.
  ConvInt8RangeFn conv_int8_direct7 = nullptr;
  // The int16 conv of a camera's pixels (kernels/conv2d_int16.h) at avx2 and
  // above (PackConvRowPairs weights); nullptr elsewhere (the reference runs).
  ConvInt16RangeFn conv_int16 = nullptr;
  Im2colU8Fn im2col_u8 = nullptr;
  QuantizePixelsFn quantize_pixels = nullptr;
  LinearRowsFn linear_f32 = nullptr;
  LinearF16RowsFn linear_f16 = nullptr;
  LinearInt8RowsFn linear_int8 = nullptr;
  SoftmaxLogitsFn softmax_logits = nullptr;
  MaxPoolRowsFn maxpool3x3s2 = nullptr;
  FmaChainsFn fma_chains = nullptr;  // the FMA peak loop (bench --peak)
  int fma_lanes = 4;                 // floats per FMA of fma_chains
  // Each member's variant, e.g. "avx512" or "portable", for inspect.
  const char* conv_isa = "";
  const char* gemm_u8s8_isa = "";
  const char* conv_int8_direct_isa = "";
  const char* conv_int8_direct7_isa = "";
  const char* conv_int16_isa = "";
  const char* linear_isa = "";
  const char* linear_int8_isa = "";
  const char* linear_f16_isa = "";
  const char* conv_f16_isa = "";
  const char* conv_bf16_isa = "";
  const char* maxpool_isa = "";
};

// The table of `level` (built once per level; `level` must be one the CPU runs).
const KernelTable& KernelsFor(CpuLevel level);

// Each family fills its members for `level` (kernels/fast/*.cc).
void InitConvDirect(CpuLevel level, KernelTable* t);
void InitConvWinograd(CpuLevel level, KernelTable* t);
void InitConvF16(CpuLevel level, KernelTable* t);
void InitConvBf16(CpuLevel level, KernelTable* t);
void InitConvInt8(CpuLevel level, KernelTable* t);
void InitLinear(CpuLevel level, KernelTable* t);
void InitLinearF16(CpuLevel level, KernelTable* t);
void InitLinearInt8(CpuLevel level, KernelTable* t);
void InitSpatialSoftmax(CpuLevel level, KernelTable* t);
void InitMaxPool(CpuLevel level, KernelTable* t);
void InitFmaPeak(CpuLevel level, KernelTable* t);

}  // namespace hydra
