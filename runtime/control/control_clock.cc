#include "hydra/control_clock.h"

#include <chrono>

namespace hydra {

double SteadyClock::Now() {
  const auto since_origin = std::chrono::steady_clock::now().time_since_epoch();
  return std::chrono::duration<double>(since_origin).count();
}

}  // namespace hydra
