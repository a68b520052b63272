// LiveLoop: the robot-side control loop. It owns a Policy, a ModeMachine and
// an optional SegmentChecker; observations arrive whenever the robot has them,
// each with its timestamp, into one latest-value slot per policy input; a
// timer calls Tick() once per control period.
//
//   std::unique_ptr<hydra::LiveLoop> loop;
//   hydra::Status s = hydra::LiveLoop::Create(std::move(policy), std::move(checker), {}, &loop);
//   loop->SetImage("image", frame, stamp_s);          // from the camera callback
//   loop->SetLowDim("ee_position", pos, 3, stamp_s);  // from the robot state callback
//   hydra::LiveTick tick;
//   loop->Tick(&tick);                                // from the 10 Hz timer
//   send(tick.result.command);                        // a hold is a command too
//
// Each Tick(), in this order (the first failure decides):
//   1. every input's slot holds a frame or vector (else kStale: "never
//      received"), the last Set of it was accepted (else kInvalidInput), its
//      stamp is at most max_age_s old (else kStale) and not more than
//      max_skew_s ahead of the clock (else kInvalidInput);
//   2. the newest minus the oldest stamp is at most max_skew_s (else kSkewed);
//   3. the end-effector pose (the policy's pose inputs, FindPoseInputs) is
//      finite with a unit quaternion (else kInvalidInput);
//   4. the policy steps on the slots (a frame or vector it refuses:
//      kInvalidInput; a non-finite output: kUnsafe) and the mode machine ticks
//      on its output and that pose (an error: kUnsafe);
//   5. the clock read after 4 minus the one read at the tick's start is at
//      most deadline_s (else kDeadlineMissed).
// A tick that fails in 4 or 5 is undone: the LSTM state, the policy's tick
// counter and the mode machine's state are restored to what they were before
// it (nothing is half-updated; the next tick steps from the same state), and
// the outputs are discarded. A failed tick sends a hold: source kHold,
// action_dim the policy's, a zero delta in dims 0..5 and, past them (the
// gripper), the last command that was not a hold (zeros before the first).
//
// Time: the loop's ControlClock (injected, or a SteadyClock) is read twice per
// tick, at its start and after step 4; stamps must be in its time base. The
// mode machine runs on control time instead: tick_seconds per committed
// (non-hold) tick, from 0, as `hydra-rt run --events` replays an episode, so a
// recording of the committed ticks replays to the same commands bit for bit.
//
// Set*() copy the data into the slot (a slot's memory is kept and reused, so
// a steady stream of same-size frames allocates nothing), so the caller's
// buffer may be reused at once. Tick() allocates nothing unless it fails.
// Not synchronized: call every method from one thread (or serialize them).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hydra/control_clock.h"
#include "hydra/export.h"
#include "hydra/mode_machine.h"
#include "hydra/observation.h"
#include "hydra/policy.h"
#include "hydra/policy_output.h"
#include "hydra/segment_checker.h"
#include "hydra/status.h"

namespace hydra {

struct LiveLoopOptions {
  ModeMachineConfig machine;  // RealRobot() controller, 5 s timeout
  double tick_seconds = 0.1;  // control time per committed tick (the mode machine's clock)
  double max_age_s = 0.15;    // oldest acceptable input stamp, relative to the tick's start
  double max_skew_s = 0.1;    // largest acceptable spread of the input stamps
  double deadline_s = 0.08;   // longest acceptable policy step + mode machine tick
  // The loop's clock; must outlive the loop. nullptr: a SteadyClock the loop owns.
  ControlClock* clock = nullptr;
};

enum class HoldReason { kNone, kStale, kSkewed, kDeadlineMissed, kInvalidInput, kUnsafe };
constexpr int kHoldReasons = 6;

// "none", "stale", "skewed", "deadline_missed", "invalid_input", "unsafe".
HYDRA_API const char* HoldReasonName(HoldReason reason);

struct LiveTick {
  HoldReason hold = HoldReason::kNone;  // kNone: the command is the mode machine's
  TickResult result;    // the command (a hold on failure) and the machine's event (default on hold)
  PolicyOutput output;  // the policy's output of a committed tick
  std::string detail;   // why it held, naming the input and the numbers; "" when committed
  double start_s = 0.0;    // the clock at the tick's start
  double elapsed_s = 0.0;  // clock time of steps 4 (0 when the tick failed before them)
  int64_t tick = -1;       // the committed tick's index (0, 1, ...); -1 on a hold
};

struct LiveCounters {
  int64_t ticks = 0;                       // Tick() calls since Create or Reset
  std::array<int64_t, kHoldReasons> by{};  // indexed by HoldReason; by[kNone] = committed ticks
  int64_t count(HoldReason r) const { return by[static_cast<int>(r)]; }
};

// Indices into config.low_dim of the end-effector pose inputs: the HYDRA
// authors' ee_position [3] + ee_orientation [4] (xyzw), or robomimic's
// robot0_eef_pos + robot0_eef_quat; kInvalidArgument naming both pairs when
// the policy has neither.
HYDRA_API Status FindPoseInputs(const ModelConfig& config, int* position, int* orientation);

class HYDRA_API LiveLoop {
 public:
  // `checker` may be null (no segment checks). kInvalidArgument for a policy
  // without pose inputs, bad mode machine parameters, or limits that are not
  // finite and > 0.
  static Status Create(std::unique_ptr<Policy> policy, std::unique_ptr<SegmentChecker> checker,
                       const LiveLoopOptions& options, std::unique_ptr<LiveLoop>* out);
  ~LiveLoop();
  LiveLoop(const LiveLoop&) = delete;
  LiveLoop& operator=(const LiveLoop&) = delete;

  // Stores an observation and its stamp (seconds, the clock's time base).
  // kNotFound for a name that is not an input of that kind. kInvalidArgument
  // for null data, a malformed frame (a size <= 0, a row stride shorter than
  // a row), a vector of the wrong size or a non-finite stamp: the slot then
  // holds that error, and ticks hold (kInvalidInput) until a good Set. A
  // frame the policy cannot read (its size) is refused by the tick's step.
  Status SetImage(std::string_view name, const ImageView& frame, double stamp_s);
  Status SetLowDim(std::string_view name, const float* data, int size, double stamp_s);

  // One control tick; always fills *out (see the header comment).
  void Tick(LiveTick* out);

  // New episode: the policy's and the mode machine's state, control time,
  // the slots (so every input must arrive again) and the counters.
  void Reset();

  const LiveCounters& counters() const;
  // The inputs of the last committed tick (views into the slots, valid until
  // the next Set* or Reset), for a recorder.
  const Observation& observation() const;
  const Policy& policy() const;
  Policy& policy();
  const LiveLoopOptions& options() const;

 private:
  class Impl;
  explicit LiveLoop(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hydra
