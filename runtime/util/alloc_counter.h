// Counts heap allocations (malloc family, and so operator new and OpenCV's
// allocator) made by this process while counting is on.
#pragma once

#include <cstddef>

namespace hydra::testing {

void StartCountingAllocations();
// Stops counting and returns the number of allocations since the start.
size_t StopCountingAllocations();

}  // namespace hydra::testing
