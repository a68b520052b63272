#include <algorithm>
#include <numeric>
#include <string>

#include "arena/arena.h"

namespace hydra {
namespace {

size_t AlignUp(size_t n, size_t a) { return (n + a - 1) / a * a; }

bool LifetimesOverlap(const BufferLifetime& a, const BufferLifetime& b) {
  return a.first <= b.last && b.first <= a.last;
}

}  // namespace

ArenaPlan PlanArena(const std::vector<BufferLifetime>& buffers, size_t alignment) {
  std::vector<size_t> order(buffers.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return buffers[a].bytes > buffers[b].bytes; });
  ArenaPlan plan;
  plan.offsets.assign(buffers.size(), 0);
  std::vector<size_t> placed;
  for (size_t id : order) {
    const size_t size = AlignUp(buffers[id].bytes, alignment);
    // Intervals taken by already placed buffers that are alive at the same time.
    std::vector<std::pair<size_t, size_t>> taken;
    for (size_t other : placed)
      if (LifetimesOverlap(buffers[id], buffers[other]))
        taken.emplace_back(plan.offsets[other],
                           plan.offsets[other] + AlignUp(buffers[other].bytes, alignment));
    std::sort(taken.begin(), taken.end());
    size_t offset = 0;
    for (const auto& t : taken) {
      if (offset + size <= t.first) break;
      offset = std::max(offset, t.second);
    }
    plan.offsets[id] = offset;
    plan.total_bytes = std::max(plan.total_bytes, offset + size);
    placed.push_back(id);
  }
  return plan;
}

Status VerifyArenaPlan(const std::vector<BufferLifetime>& buffers, const ArenaPlan& plan,
                       size_t alignment) {
  if (plan.offsets.size() != buffers.size())
    return Status(StatusCode::kFailedPrecondition, "arena plan has the wrong buffer count");
  for (size_t i = 0; i < buffers.size(); ++i) {
    if (plan.offsets[i] % alignment != 0 || plan.offsets[i] + buffers[i].bytes > plan.total_bytes)
      return Status(StatusCode::kFailedPrecondition,
                    "arena buffer " + std::to_string(i) + " is misaligned or out of the arena");
    for (size_t j = i + 1; j < buffers.size(); ++j) {
      if (!LifetimesOverlap(buffers[i], buffers[j])) continue;
      const size_t a0 = plan.offsets[i], a1 = a0 + buffers[i].bytes;
      const size_t b0 = plan.offsets[j], b1 = b0 + buffers[j].bytes;
      if (a0 < b1 && b0 < a1)
        return Status(StatusCode::kFailedPrecondition, "arena buffers " + std::to_string(i) +
                                                           " and " + std::to_string(j) +
                                                           " are alive together and overlap");
    }
  }
  return Status::Ok();
}

}  // namespace hydra
