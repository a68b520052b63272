// Google Benchmark of the encoder's convolutions, one ResNet-18 shape each
// (the authors' layout at 84x84, both cameras in one batch): the fp32 conv,
// the whole int8 conv, and the int8 conv's phases. Rates are GMAC/s.
// f32/conv2t runs the fp32 conv split over two workers (ParallelConv), as
// the runtime does with two threads. f32/winograd[2t] runs the 3x3 / 1 convs
// as Winograd F(2x2, 3x3) (including layer4, which the runtime keeps
// direct); its GMAC/s counts the direct conv's MACs, so the rates compare.
// bf16/conv[2t] runs the bf16 compute conv (input rounding included) where
// the CPU has AVX512_BF16; int16/conv[2t] the stem's int16 conv of pixels.
//   build/bench/conv_kernels_bench [--benchmark_filter=int8]
#include <benchmark/benchmark.h>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "encoder_conv_shapes.h"
#include "kernels/conv2d.h"
#include "kernels/conv2d_bf16.h"
#include "kernels/conv2d_int16.h"
#include "kernels/conv2d_int8.h"
#include "kernels/packing/weight_packing.h"
#include "kernels/quantize.h"
#include "net/parallel_ops.h"
#include "util/worker_pool.h"

namespace hydra {
namespace {

struct Data {
  std::vector<float> in, weight, bias, out, w_scale;
  std::vector<int8_t> qweight;
  std::vector<uint8_t> qscratch;
  // The convs' epilogue: bias + ReLU.
  ConvEpilogue Epilogue() const {
    ConvEpilogue e;
    e.bias = bias.data();
    e.relu = true;
    return e;
  }
  fast::Int8Scratch Int8Parts(const ConvShape& s) { return {s, qscratch.data()}; }
};

Data MakeData(const ConvShape& s) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  Data d;
  d.in.resize(size_t(s.in_channels) * s.in_pixels());
  for (auto& v : d.in) v = u(rng);
  d.weight.resize(size_t(s.out_channels) * s.patch());
  for (auto& v : d.weight) v = u(rng) - 0.5f;
  d.qweight.resize(size_t(s.out_channels) * s.int8_patch());
  for (auto& v : d.qweight) v = static_cast<int8_t>(int(rng() % 255) - 127);
  d.bias.assign(s.out_channels, 0.1f);
  d.w_scale.assign(s.out_channels, 0.01f);
  d.out.resize(size_t(s.out_channels) * s.out_columns());
  d.qscratch.resize(fast::ConvInt8ScratchBytes(s));
  return d;
}

// The table the runtime would use on this CPU, capped by HYDRA_CPU as the
// runtime's (weights here are random, so their layout does not matter).
const KernelTable& Kernels() {
  static const CpuLevel level = [] {
    CpuLevel l = CpuLevel::kBaseline;
    const Status s = ResolveCpuLevel(std::getenv("HYDRA_CPU"), &l);
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.message().c_str());
      std::exit(2);
    }
    return l;
  }();
  return KernelsFor(level);
}

double Macs(const ConvShape& s) { return double(s.out_channels) * s.patch() * s.out_columns(); }

void SetRate(benchmark::State& state, const ConvShape& s) {
  state.counters["GMAC/s"] = benchmark::Counter(
      Macs(s) * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kIsIterationInvariant);
}

void ConvF32(benchmark::State& state, ConvShape s) {
  Data d = MakeData(s);
  const ConvEpilogue e = d.Epilogue();
  for (auto _ : state) fast::Conv2d(Kernels(), s, d.in.data(), d.weight.data(), e, d.out.data());
  SetRate(state, s);
}

void ConvF32TwoThreads(benchmark::State& state, ConvShape s) {
  Data d = MakeData(s);
  const ConvEpilogue e = d.Epilogue();
  WorkerPool pool(2);
  for (auto _ : state)
    ParallelConv(&pool, Kernels(), s, d.in.data(), d.weight.data(), e, d.out.data());
  SetRate(state, s);
}

void ConvWinograd(benchmark::State& state, ConvShape s, int threads) {
  Data d = MakeData(s);
  const ConvEpilogue e = d.Epilogue();
  std::vector<float> u(fast::WinogradWeightFloats(s));
  fast::WinogradWeights(s, d.weight.data(), u.data());
  std::vector<float> scratch(fast::WinogradScratchFloats(s) * threads);
  WorkerPool pool(threads);
  for (auto _ : state)
    ParallelConvWinograd(&pool, Kernels(), s, d.in.data(), u.data(), e, scratch.data(),
                         d.out.data());
  SetRate(state, s);
}

void ConvBf16(benchmark::State& state, ConvShape s, int threads) {
  Data d = MakeData(s);
  const ConvEpilogue e = d.Epilogue();
  std::vector<uint16_t> oihw(d.weight.size()), packed(PackedConvRowPairValues(s));
  std::vector<uint16_t> in_bf16(d.in.size());
  ref::RoundToBf16(oihw.size(), d.weight.data(), oihw.data());
  PackConvRowPairs(s, oihw.data(), packed.data());
  WorkerPool pool(threads);
  for (auto _ : state)
    ParallelConvBf16(&pool, Kernels(), s, d.in.data(), packed.data(), e, in_bf16.data(),
                     d.out.data());
  SetRate(state, s);
}

void ConvInt8(benchmark::State& state, ConvShape s) {
  Data d = MakeData(s);
  const ConvEpilogue e = d.Epilogue();
  for (auto _ : state)
    fast::Conv2dInt8(Kernels(), s, d.in.data(), d.qweight.data(), d.w_scale.data(), e,
                     d.qscratch.data(), d.out.data());
  SetRate(state, s);
}

// The direct int8 conv (where the table has it), quantization included, on
// `threads` workers as the runtime runs it.
void ConvInt8Direct(benchmark::State& state, ConvShape s, int threads) {
  Data d = MakeData(s);
  const ConvEpilogue e = d.Epilogue();
  std::vector<int8_t> packed(PackedConvInt8Bytes(s));
  PackConvInt8Quads(s, d.qweight.data(), packed.data());
  std::vector<uint8_t> in_q(size_t(s.int8_channels()) * s.in_pixels());
  WorkerPool pool(threads);
  for (auto _ : state)
    ParallelConvInt8Direct(&pool, Kernels(), Kernels().conv_int8_direct, s, d.in.data(),
                           packed.data(), d.w_scale.data(), e, in_q.data(), d.out.data());
  SetRate(state, s);
}

// The int16 conv of pixels (the stem only: depth <= kInt16MaxDepth): the
// input is whole pixel values 0..255, as a frame's.
void ConvInt16(benchmark::State& state, ConvShape s, int threads) {
  Data d = MakeData(s);
  for (auto& v : d.in) v = static_cast<float>(static_cast<int>(v * 255.f));
  const ConvEpilogue e = d.Epilogue();
  std::vector<int16_t> oihw(size_t(s.out_channels) * s.patch());
  for (size_t i = 0; i < oihw.size(); ++i)
    oihw[i] = static_cast<int16_t>(int(i * 7919 % 65535) - 32767);
  std::vector<uint16_t> packed(PackedConvRowPairValues(s));
  PackConvRowPairs(s, reinterpret_cast<const uint16_t*>(oihw.data()), packed.data());
  std::vector<int16_t> in_q(size_t(s.in_channels) * s.in_pixels() + kInt16InputSlack);
  WorkerPool pool(threads);
  for (auto _ : state)
    ParallelConvInt16(&pool, Kernels(), s, d.in.data(),
                      reinterpret_cast<const int16_t*>(packed.data()), d.w_scale.data(), 1.f, e,
                      in_q.data(), d.out.data());
  SetRate(state, s);
}

#if defined(__x86_64__) && defined(__GNUC__)
// The VPDPBUSD roofline: 12 independent zmm chains (enough to cover its
// latency), 64 multiply-adds each per instruction; the rate is in GMAC/s as
// the convs' (a MAC is 2 ops).
__attribute__((target("avx512f,avx512bw,avx512vnni"), noinline)) int VnniChains(long iterations) {
  constexpr int kChains = 12;
  __m512i acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = _mm512_set1_epi32(i);
  const __m512i a = _mm512_set1_epi32(0x01020304), b = _mm512_set1_epi32(0x01FF01FF);
  for (long n = 0; n < iterations; ++n)
    for (int i = 0; i < kChains; ++i) acc[i] = _mm512_dpbusd_epi32(acc[i], a, b);
  __m512i sum = acc[0];
  for (int i = 1; i < kChains; ++i) sum = _mm512_add_epi32(sum, acc[i]);
  int lanes[16];
  _mm512_storeu_si512(lanes, sum);
  return lanes[0];
}

void VnniPeak(benchmark::State& state) {
  constexpr long kIterations = 1 << 16;
  for (auto _ : state) {
    long iterations = kIterations;
    benchmark::DoNotOptimize(iterations);  // a call per benchmark iteration
    benchmark::DoNotOptimize(VnniChains(iterations));
  }
  state.counters["GMAC/s"] =
      benchmark::Counter(12.0 * 64 * kIterations * 1e-9,
                         benchmark::Counter::kIsRate | benchmark::Counter::kIsIterationInvariant);
}
#endif

// The int8 conv's phases: input quantization, im2col, GEMM.
void Int8Quantize(benchmark::State& state, ConvShape s) {
  Data d = MakeData(s);
  for (auto _ : state) {
    const float scale = U8Scale(d.in.size(), d.in.data());
    fast::QuantizeToPixelMajor(Kernels(), s, d.in.data(), scale, 0, s.in_pixels(),
                               d.Int8Parts(s).in_q);
  }
}

void Int8Im2col(benchmark::State& state, ConvShape s) {
  Data d = MakeData(s);
  const fast::Int8Scratch parts = d.Int8Parts(s);
  for (auto _ : state)
    fast::Im2colU8Columns(Kernels(), s, parts.in_q, 0, s.out_columns(), parts.packed);
}

void Int8Gemm(benchmark::State& state, ConvShape s) {
  Data d = MakeData(s);
  const ConvEpilogue e = d.Epilogue();
  const uint8_t* packed = d.Int8Parts(s).packed;
  for (auto _ : state)
    Kernels().gemm_u8s8(0, s.out_channels, 0, fast::GemmPanels(s.out_columns()), s.out_columns(),
                        s.int8_patch(), d.qweight.data(), packed, d.w_scale.data(), 0.01f, e,
                        d.out.data());
  SetRate(state, s);
}

int Register() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (Kernels().conv_int8_direct) benchmark::RegisterBenchmark("int8/vnni_peak", VnniPeak);
#endif
  for (const bench::NamedShape& n : bench::kEncoderConvs) {
    const std::string name = n.name;
    benchmark::RegisterBenchmark(("f32/conv/" + name).c_str(), ConvF32, n.shape);
    benchmark::RegisterBenchmark(("f32/conv2t/" + name).c_str(), ConvF32TwoThreads, n.shape)
        ->UseRealTime();
    if (n.shape.kernel == 3 && n.shape.stride == 1) {
      benchmark::RegisterBenchmark(("f32/winograd/" + name).c_str(), ConvWinograd, n.shape, 1);
      benchmark::RegisterBenchmark(("f32/winograd2t/" + name).c_str(), ConvWinograd, n.shape, 2)
          ->UseRealTime();
    }
    if (Kernels().conv_bf16) {
      benchmark::RegisterBenchmark(("bf16/conv/" + name).c_str(), ConvBf16, n.shape, 1);
      benchmark::RegisterBenchmark(("bf16/conv2t/" + name).c_str(), ConvBf16, n.shape, 2)
          ->UseRealTime();
    }
    benchmark::RegisterBenchmark(("int8/conv/" + name).c_str(), ConvInt8, n.shape);
    if (Kernels().conv_int8_direct) {
      benchmark::RegisterBenchmark(("int8/direct/" + name).c_str(), ConvInt8Direct, n.shape, 1);
      benchmark::RegisterBenchmark(("int8/direct2t/" + name).c_str(), ConvInt8Direct, n.shape, 2)
          ->UseRealTime();
    }
    if (Kernels().conv_int16 && n.shape.patch() <= kInt16MaxDepth) {
      benchmark::RegisterBenchmark(("int16/conv/" + name).c_str(), ConvInt16, n.shape, 1);
      benchmark::RegisterBenchmark(("int16/conv2t/" + name).c_str(), ConvInt16, n.shape, 2)
          ->UseRealTime();
    }
    benchmark::RegisterBenchmark(("int8/quantize/" + name).c_str(), Int8Quantize, n.shape);
    benchmark::RegisterBenchmark(("int8/im2col/" + name).c_str(), Int8Im2col, n.shape);
    benchmark::RegisterBenchmark(("int8/gemm/" + name).c_str(), Int8Gemm, n.shape);
  }
  return 0;
}

const int registered = Register();

}  // namespace
}  // namespace hydra

BENCHMARK_MAIN();
