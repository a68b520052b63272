#include <gtest/gtest.h>

#include "arena/arena.h"

namespace hydra {
namespace {

TEST(Arena, ReusesMemoryOfDeadBuffers) {
  // A chain: each buffer lives for two consecutive ops.
  std::vector<BufferLifetime> b;
  for (int i = 0; i < 10; ++i) b.push_back({1000, i, i + 1});
  const ArenaPlan plan = PlanArena(b);
  ASSERT_TRUE(VerifyArenaPlan(b, plan).ok());
  EXPECT_EQ(plan.total_bytes, 2 * 1024u);  // two live at once, 64-aligned
}

TEST(Arena, KeepsLiveBuffersApart) {
  std::vector<BufferLifetime> b = {{100, 0, 9}, {5000, 2, 3}, {64, 3, 4}, {7000, 5, 6}, {1, 9, 9}};
  const ArenaPlan plan = PlanArena(b);
  ASSERT_TRUE(VerifyArenaPlan(b, plan).ok());
  EXPECT_LT(plan.total_bytes, 100u + 5000 + 64 + 7000 + 1 + 5 * 64);
  for (size_t o : plan.offsets) EXPECT_EQ(o % 64, 0u);
}

TEST(Arena, VerifierRejectsOverlapOfLiveBuffers) {
  std::vector<BufferLifetime> b = {{128, 0, 2}, {128, 1, 3}};
  ArenaPlan bad;
  bad.offsets = {0, 64};
  bad.total_bytes = 256;
  const Status s = VerifyArenaPlan(b, bad);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("overlap"), std::string::npos);
}

}  // namespace
}  // namespace hydra
