// ControlClock: where the ModeMachine reads control time (seconds). Injected
// so tests and replays are exact; the machine reads it once per tick.
#pragma once

#include "hydra/export.h"

namespace hydra {

class HYDRA_API ControlClock {
 public:
  virtual ~ControlClock() = default;
  // Seconds since an arbitrary origin; must not decrease between calls.
  virtual double Now() = 0;
};

// Monotonic wall time (std::chrono::steady_clock).
class HYDRA_API SteadyClock : public ControlClock {
 public:
  double Now() override;
};

// Time set by the caller: tests, replays, or a loop that counts control time
// from robot timestamps or tick numbers.
class HYDRA_API ManualClock : public ControlClock {
 public:
  explicit ManualClock(double start_s = 0.0) : now_(start_s) {}
  double Now() override { return now_; }
  void Set(double now_s) { now_ = now_s; }
  void Advance(double dt_s) { now_ += dt_s; }

 private:
  double now_;
};

}  // namespace hydra
