// Arena planning: every activation and scratch buffer of a step lives in one
// buffer planned at load. Lifetimes are step-op index ranges known from the
// fixed architecture; the planner places buffers largest-first into the
// lowest offset that is free over their whole lifetime.
#pragma once

#include <cstddef>
#include <vector>

#include "hydra/status.h"

namespace hydra {

struct BufferLifetime {
  size_t bytes = 0;
  int first = 0;  // first op that touches the buffer
  int last = 0;   // last op that touches it (inclusive)
};

struct ArenaPlan {
  std::vector<size_t> offsets;  // per buffer, multiples of `alignment`
  size_t total_bytes = 0;
};

ArenaPlan PlanArena(const std::vector<BufferLifetime>& buffers, size_t alignment = 64);

// Proves the plan: every buffer fits and no two buffers live at the same
// time share a byte. The error names the two buffers.
Status VerifyArenaPlan(const std::vector<BufferLifetime>& buffers, const ArenaPlan& plan,
                       size_t alignment = 64);

}  // namespace hydra
