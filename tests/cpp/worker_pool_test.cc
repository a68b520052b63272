#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <vector>

#include "kernels/conv2d_f16.h"
#include "kernels/packing/weight_packing.h"
#include "net/parallel_ops.h"
#include "util/worker_pool.h"

namespace hydra {
namespace {

struct Counts {
  std::vector<std::atomic<int>> calls;
  std::atomic<int> wrong_count{0};
  explicit Counts(int n) : calls(n) {}
};

TEST(WorkerPool, EveryParticipantRunsOncePerRun) {
  for (int participants : {1, 2, 3}) {
    WorkerPool pool(participants);
    ASSERT_EQ(pool.workers(), participants);
    Counts counts(participants);
    for (int run = 0; run < 2000; ++run)
      pool.Run(
          [](void* ctx, int i, int n) {
            auto* c = static_cast<Counts*>(ctx);
            c->calls[i].fetch_add(1);
            if (n != static_cast<int>(c->calls.size())) c->wrong_count.fetch_add(1);
          },
          &counts);
    for (auto& c : counts.calls) EXPECT_EQ(c.load(), 2000);
    EXPECT_EQ(counts.wrong_count.load(), 0);
  }
}

TEST(SplitRange, CoversTheRangeAtAlignedCuts) {
  for (int total : {0, 1, 5, 6, 7, 64, 1000, 4000}) {
    for (int count : {1, 2, 3, 4}) {
      int expect_begin = 0;
      for (int i = 0; i < count; ++i) {
        int b, e;
        SplitRange(total, 6, i, count, &b, &e);
        EXPECT_EQ(b, expect_begin);
        EXPECT_LE(b, e);
        if (i + 1 < count) {
          EXPECT_EQ(e % 6, 0);
        }
        expect_begin = e;
      }
      EXPECT_EQ(expect_begin, total);
    }
  }
}

TEST(ParallelKernels, AnyWorkerCountGivesBitwiseIdenticalResults) {
  // Few pixels (the workers split channel blocks), then many (they split pixels).
  for (const ConvShape s :
       {ConvShape{7, 11, 9, 48, 3, 2, 1, 2}, ConvShape{8, 30, 30, 32, 3, 1, 1}}) {
    std::vector<float> in(size_t(s.in_channels) * s.in_pixels());
    std::vector<float> w(size_t(s.out_channels) * s.patch()), bias(s.out_channels);
    for (size_t i = 0; i < in.size(); ++i) in[i] = float((i * 7919) % 101) / 50.f - 1.f;
    for (size_t i = 0; i < w.size(); ++i) w[i] = float((i * 104729) % 97) / 48.f - 1.f;
    for (size_t i = 0; i < bias.size(); ++i) bias[i] = 0.1f * i;
    ConvEpilogue e;
    e.bias = bias.data();
    e.relu = true;
    std::vector<uint16_t> w_half(w.size()), in_half(in.size());
    ref::RoundToHalf(w.size(), w.data(), w_half.data());
    std::vector<float> f16_want(size_t(s.out_channels) * s.out_columns());
    ref::RoundToHalf(in.size(), in.data(), in_half.data());
    ref::Conv2dF16(s, in_half.data(), w_half.data(), e, f16_want.data());
    const KernelTable& k = KernelsFor(DetectedCpuLevel());
    std::vector<float> blocked(w.size());
    std::vector<uint16_t> half_blocked(w.size());
    PackConvBlocked(s, w.data(), blocked.data());
    PackConvBlocked(s, w_half.data(), half_blocked.data());
    std::vector<std::vector<float>> outs, pool_outs, lin_outs;
    for (int workers : {1, 2, 3}) {
      WorkerPool pool(workers);
      std::vector<float> out(size_t(s.out_channels) * s.out_columns());
      ParallelConv(&pool, k, s, in.data(), blocked.data(), e, out.data());
      outs.push_back(out);
      // f16 compute: the FP16 kernel, where the CPU has one.
      if (k.conv_f16 != nullptr) {
        std::fill(in_half.begin(), in_half.end(), 0);
        std::vector<float> f16_out(out.size(), NAN);
        ParallelConvF16(&pool, k, s, in.data(), half_blocked.data(), e, in_half.data(),
                        f16_out.data());
        EXPECT_EQ(0, std::memcmp(f16_out.data(), f16_want.data(), sizeof(float) * out.size()))
            << workers << " workers, " << CpuLevelName(k.level);
      }
      std::vector<float> pooled(size_t(s.batch) * ((s.in_height - 1) / 2 + 1) *
                                ((s.in_width - 1) / 2 + 1) * s.in_channels);
      ParallelMaxPool3x3s2(&pool, k, s.batch, s.in_height, s.in_width, s.in_channels, in.data(),
                           pooled.data());
      pool_outs.push_back(pooled);
      std::vector<float> y(11);  // 11 x 53 of w, x from `in`, bias from `bias`
      ParallelLinear(&pool, k, 11, 53, w.data(), bias.data(), in.data(), y.data());
      lin_outs.push_back(y);
    }
    for (int i : {1, 2}) {
      EXPECT_EQ(outs[0], outs[i]);
      EXPECT_EQ(pool_outs[0], pool_outs[i]);
      EXPECT_EQ(lin_outs[0], lin_outs[i]);
    }
  }
}

}  // namespace
}  // namespace hydra
