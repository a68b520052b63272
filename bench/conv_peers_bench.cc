// conv_peers_bench: hydra-rt's fp32 conv (the kernel the runtime picks per
// shape: Winograd or direct) beside oneDNN and XNNPACK
// (Debian's libdnnl-dev 2.6 and libxnnpack-dev) on the encoder's conv
// shapes, NHWC activations, bias + ReLU, weights reordered once before
// timing. Prints per conv the median ms of each (runs interleaved), the
// share of the FMA peak, the ratio hydra-rt / peer, and the heap
// allocations one call makes (a peer behind the kernel interface would have
// to make none: Policy::Step allocates nothing).
//
//   conv_peers_bench [--threads 1|2] [--runs N] [--filter SUBSTRING]
#include <omp.h>
#include <xnnpack.h>
#include <dnnl.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "encoder_conv_shapes.h"
#include "kernels/conv2d.h"
#include "kernels/fast/fma_peak.h"
#include "kernels/packing/weight_packing.h"
#include "net/parallel_ops.h"
#include "util/alloc_counter.h"
#include "util/worker_pool.h"

namespace hydra::bench {
namespace {

double Seconds(const std::function<void()>& fn) {
  const auto t0 = std::chrono::steady_clock::now();
  fn();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

size_t AllocationsOf(const std::function<void()>& fn) {
  testing::StartCountingAllocations();
  fn();
  return testing::StopCountingAllocations();
}

double FmaPeakFlops() {
  const KernelTable& k = KernelsFor(DetectedCpuLevel());
  constexpr long kIterations = 2000000;
  volatile float sink = 0.f;
  double best = 1e9;
  for (int i = 0; i < 5; ++i)
    best = std::min(best, Seconds([&] { sink = sink + k.fma_chains(kIterations); }));
  return FmaFlopsPerIteration(k) * kIterations / best;
}

// One conv's operands: NHWC input, [Cout, Cin, k, k] weights, bias.
struct Operands {
  explicit Operands(const ConvShape& s)
      : in(s.in_pixels() * s.in_channels),
        w(size_t(s.out_channels) * s.patch()),
        bias(s.out_channels) {
    for (size_t i = 0; i < in.size(); ++i) in[i] = float((i * 7919) % 101) / 101.f;
    for (size_t i = 0; i < w.size(); ++i) w[i] = float((i * 104729) % 97) / 97.f - 0.5f;
    for (size_t i = 0; i < bias.size(); ++i) bias[i] = 0.01f * float(i % 7);
  }
  float W(const ConvShape& s, int o, int i, int ky, int kx) const {
    return w[((size_t(o) * s.in_channels + i) * s.kernel + ky) * s.kernel + kx];
  }
  std::vector<float> in, w, bias;
};

// A conv ready to run, and which implementation it is.
struct Runner {
  std::function<void()> run;
  std::string impl;
};

Runner HydraConv(const ConvShape& s, const Operands& x, WorkerPool* pool, std::vector<float>* out) {
  const KernelTable& k = KernelsFor(DetectedCpuLevel());
  auto blocked = std::make_shared<std::vector<float>>(x.w.size());
  PackConvBlocked(s, x.w.data(), blocked->data());
  ConvEpilogue e;
  e.bias = x.bias.data();
  e.relu = true;
  // The kernel the runtime picks for the shape: Winograd or direct.
  if (fast::WinogradSuits(s)) {
    auto u = std::make_shared<std::vector<float>>(fast::WinogradWeightFloats(s));
    fast::WinogradWeights(s, x.w.data(), u->data());
    auto scratch =
        std::make_shared<std::vector<float>>(fast::WinogradScratchFloats(s) * pool->workers());
    return {[=, &x] {
              ParallelConvWinograd(pool, k, s, x.in.data(), u->data(), e, scratch->data(),
                                   out->data());
            },
            "hydra-rt Winograd"};
  }
  return {[=, &x, &k] { ParallelConv(pool, k, s, x.in.data(), blocked->data(), e, out->data()); },
          "hydra-rt direct"};
}

Runner OneDnnConv(const ConvShape& s, const Operands& x, const dnnl::engine& eng,
                  dnnl::stream* strm, std::vector<float>* out) {
  using namespace dnnl;
  using dt = memory::data_type;
  using tag = memory::format_tag;
  const memory::dims src{s.batch, s.in_channels, s.in_height, s.in_width};
  const memory::dims wei{s.out_channels, s.in_channels, s.kernel, s.kernel};
  const memory::dims dst{s.batch, s.out_channels, s.out_height(), s.out_width()};
  const memory::dims stride{s.stride, s.stride}, pad{s.pad, s.pad};
  const convolution_forward::desc d(prop_kind::forward_inference, algorithm::convolution_direct,
                                    memory::desc(src, dt::f32, tag::nhwc),
                                    memory::desc(wei, dt::f32, tag::any),
                                    memory::desc({s.out_channels}, dt::f32, tag::a),
                                    memory::desc(dst, dt::f32, tag::nhwc), stride, pad, pad);
  post_ops ops;
  ops.append_eltwise(1.f, algorithm::eltwise_relu, 0.f, 0.f);
  primitive_attr attr;
  attr.set_post_ops(ops);
  attr.set_scratchpad_mode(scratchpad_mode::user);  // its scratch from the caller, like an arena
  const convolution_forward::primitive_desc pd(d, attr, eng);
  auto user_w = memory({wei, dt::f32, tag::oihw}, eng, const_cast<float*>(x.w.data()));
  auto packed_w = std::make_shared<memory>(pd.weights_desc(), eng);
  reorder(user_w, *packed_w).execute(*strm, user_w, *packed_w);
  strm->wait();
  auto scratch = std::make_shared<memory>(pd.scratchpad_desc(), eng);
  auto args = std::make_shared<std::unordered_map<int, memory>>(std::unordered_map<int, memory>{
      {DNNL_ARG_SRC, memory(pd.src_desc(), eng, const_cast<float*>(x.in.data()))},
      {DNNL_ARG_WEIGHTS, *packed_w},
      {DNNL_ARG_BIAS, memory(pd.bias_desc(), eng, const_cast<float*>(x.bias.data()))},
      {DNNL_ARG_DST, memory(pd.dst_desc(), eng, out->data())},
      {DNNL_ARG_SCRATCHPAD, *scratch}});
  auto conv = std::make_shared<convolution_forward>(pd);
  return {[=] {
            conv->execute(*strm, *args);
            strm->wait();
          },
          std::string("oneDNN ") + pd.impl_info_str()};
}

Runner XnnpackConv(const ConvShape& s, const Operands& x, std::vector<float>* out) {
  std::vector<float> ohwi(x.w.size());  // XNNPACK's [Cout][k][k][Cin]
  for (int o = 0; o < s.out_channels; ++o)
    for (int i = 0; i < s.in_channels; ++i)
      for (int ky = 0; ky < s.kernel; ++ky)
        for (int kx = 0; kx < s.kernel; ++kx)
          ohwi[((size_t(o) * s.kernel + ky) * s.kernel + kx) * s.in_channels + i] =
              x.W(s, o, i, ky, kx);
  xnn_operator_t op = nullptr;
  if (xnn_create_convolution2d_nhwc_f32(s.pad, s.pad, s.pad, s.pad, s.kernel, s.kernel, s.stride,
                                        s.stride, 1, 1, 1, s.in_channels, s.out_channels,
                                        s.in_channels, s.out_channels, ohwi.data(), x.bias.data(),
                                        0.f, INFINITY, 0, &op) != xnn_status_success ||
      xnn_setup_convolution2d_nhwc_f32(op, s.batch, s.in_height, s.in_width, x.in.data(),
                                       out->data(), nullptr) != xnn_status_success) {
    std::fprintf(stderr, "conv_peers_bench: XNNPACK refused the conv\n");
    std::exit(2);
  }
  std::shared_ptr<xnn_operator> owned(op, xnn_delete_operator);
  return {[owned] { xnn_run_operator(owned.get(), nullptr); }, "XNNPACK (1 thread)"};
}

float MaxAbsDiff(const std::vector<float>& a, const std::vector<float>& b) {
  float m = 0.f;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

int Main(int argc, char** argv) {
  int threads = 1, runs = 30;
  std::string filter;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      threads = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) {
      runs = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--filter") && i + 1 < argc) {
      filter = argv[++i];
    } else {
      std::fprintf(stderr, "usage: conv_peers_bench [--threads 1|2] [--runs N] [--filter S]\n");
      return 2;
    }
  }
  if (threads < 1 || threads > 2 || runs < 1) {
    std::fprintf(stderr, "conv_peers_bench: --threads must be 1 or 2, --runs >= 1\n");
    return 2;
  }
  omp_set_num_threads(threads);
  if (xnn_initialize(nullptr) != xnn_status_success) {
    std::fprintf(stderr, "conv_peers_bench: xnn_initialize failed\n");
    return 2;
  }
  const double peak = FmaPeakFlops();
  std::printf(
      "conv_peers_bench: %d thread(s) (XNNPACK 1), FMA peak %.1f GFLOP/s per core, median "
      "of %d interleaved runs\n",
      threads, peak / 1e9, runs);
  std::printf("%-20s %9s %9s %9s %6s %6s %6s %8s %8s %6s\n", "conv", "hydra_ms", "onednn_ms",
              "xnnpack_ms", "hy%pk", "dn%pk", "xn%pk", "hy/dnnl", "hy/xnn", "dnnl_allocs");
  dnnl::engine eng(dnnl::engine::kind::cpu, 0);
  dnnl::stream strm(eng);
  WorkerPool pool(threads);
  std::string dnnl_impl;
  for (const NamedShape& n : kEncoderConvs) {
    if (!filter.empty() && std::string(n.name).find(filter) == std::string::npos) continue;
    const ConvShape& s = n.shape;
    const Operands x(s);
    const size_t out_n = size_t(s.out_columns()) * s.out_channels;
    std::vector<float> ours(out_n), dnnl_out(out_n), xnn_out(out_n);
    Runner runners[] = {HydraConv(s, x, &pool, &ours), OneDnnConv(s, x, eng, &strm, &dnnl_out),
                        XnnpackConv(s, x, &xnn_out)};
    dnnl_impl = runners[1].impl;
    for (Runner& r : runners) r.run();  // warm up
    if (MaxAbsDiff(ours, dnnl_out) > 1e-2f || MaxAbsDiff(ours, xnn_out) > 1e-2f) {
      std::fprintf(stderr, "conv_peers_bench: %s: the peers disagree with hydra-rt\n", n.name);
      return 1;
    }
    std::vector<double> t[3];
    for (int i = 0; i < runs; ++i)
      for (int k = 0; k < 3; ++k) t[k].push_back(Seconds(runners[k].run));
    const size_t dnnl_allocs = AllocationsOf(runners[1].run);
    const double flops = 2.0 * s.out_channels * s.patch() * s.out_columns();
    double ms[3], share[3];
    for (int k = 0; k < 3; ++k) {
      ms[k] = Median(t[k]) * 1e3;
      share[k] = 100 * flops / (ms[k] * 1e-3) / (peak * (k == 2 ? 1 : threads));
    }
    std::printf("%-20s %9.3f %9.3f %9.3f %5.0f%% %5.0f%% %5.0f%% %8.2f %8.2f %6zu\n", n.name, ms[0],
                ms[1], ms[2], share[0], share[1], share[2], ms[0] / ms[1], ms[0] / ms[2],
                dnnl_allocs);
  }
  std::printf("oneDNN implementation (last conv): %s\n", dnnl_impl.c_str());
  return 0;
}

}  // namespace
}  // namespace hydra::bench

int main(int argc, char** argv) { return hydra::bench::Main(argc, argv); }
