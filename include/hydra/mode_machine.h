// ModeMachine: HYDRA's test-time execution (paper, Algorithm "Test Time
// Execution"; the authors' HYDRAPolicy loop), one Tick() per control tick.
//
// The caller steps the policy on every tick, latched or not, so the LSTM state
// follows the real observations, and passes that tick's PolicyOutput here.
// Each tick:
//   1. mode = ModeRule(policy): argmax, or a threshold with hysteresis.
//   2. No waypoint latched and mode sparse: the predicted waypoint is latched
//      if it is valid and, with a checker, the controller's path from the
//      current pose to it (WaypointController::Path) is safe. Otherwise it is
//      not latched, the tick runs the dense action and the event says why. An
//      unsafe path may instead be shortened (UnsafePolicy::kShorten) to the
//      checker's StopBefore() pose, latched only if the path to that is safe.
//   3. Latched: release when reached (controller tolerances), else when timed
//      out, else when the re-check of the path from the current pose finds it
//      unsafe (not on the latching tick); otherwise command the controller's
//      action. While latched the policy's mode and waypoint are ignored.
//   4. Not latched after 2-3 (including the tick that released): the dense
//      action passes through. A new waypoint is latched no earlier than the
//      tick after a release.
// Waypoint commands are [controller dpos, drot, action[6..]]: everything past
// the first six dims (the gripper) comes from the dense head; the policy's
// waypoint gripper is not used. The controller's output space (metric or
// normalized) must match the policy's dense action space.
//
// Timeout tick rule: the clock is read once per tick. A waypoint latched on a
// tick reading t0 is released with kTimeout on the first later tick whose
// reading t has t - t0 >= timeout_s - 1e-9 (the 1e-9 s absorbs rounding in an
// accumulated clock). Counting the latching tick as segment tick 1, with a
// 0.1 s tick and the default 5 s timeout the controller commands ticks 1..50
// (5.0 s of motion) and tick 51 is released and runs the dense action.
//
// Error contract: Tick() never throws and always fills *out. A bad policy
// output or state (non-finite current pose, non-unit current quaternion,
// action_dim outside [6, kMaxActionDim], non-finite action or mode logits) or
// a clock that is non-finite or went backwards: returns kInvalidArgument,
// releases any latched waypoint (kInvalidInput) and commands kHold. A bad
// predicted waypoint (absent, non-finite, non-unit quaternion) is a safe
// rejection: ok status, dense action, rejection kInvalidWaypoint/kNoWaypoint.
// A checker failure counts as unsafe (kCheckFailed, or release kUnsafe).
#pragma once

#include <array>
#include <memory>
#include <string>

#include "hydra/control_clock.h"
#include "hydra/export.h"
#include "hydra/mode_rule.h"
#include "hydra/policy_output.h"
#include "hydra/pose.h"
#include "hydra/segment_checker.h"
#include "hydra/status.h"
#include "hydra/waypoint_controller.h"

namespace hydra {

enum class UnsafePolicy { kReject, kShorten };

struct ModeMachineConfig {
  WaypointControllerParams controller;  // RealRobot() by default
  ModeRuleConfig mode_rule;
  double timeout_s = 5.0;  // control-clock seconds
  UnsafePolicy unsafe = UnsafePolicy::kReject;
  bool recheck_while_following = true;
};

enum class CommandSource {
  kDense,     // the policy's dense action
  kWaypoint,  // the controller's action toward the latched waypoint
  kHold,      // error: send no new target, keep pose and gripper (action_dim 0)
};

struct Command {
  CommandSource source = CommandSource::kHold;
  int action_dim = 0;
  std::array<double, kMaxActionDim> action{};
};

enum class ReleaseReason { kNone, kReached, kTimeout, kUnsafe, kInvalidInput };

enum class LatchRejection {
  kNone,
  kNoWaypoint,        // sparse mode but the policy has no waypoint output
  kInvalidWaypoint,   // non-finite or non-unit waypoint
  kCollision,         // path touches an obstacle (check says where)
  kStartsInContact,   // the gripper already touches an obstacle
  kOutsideWorkspace,  // path leaves the workspace
  kCheckFailed,       // the checker returned an error (detail)
};

HYDRA_API const char* CommandSourceName(CommandSource source);
HYDRA_API const char* ReleaseReasonName(ReleaseReason reason);
HYDRA_API const char* LatchRejectionName(LatchRejection rejection);

struct StepEvent {
  int mode = kModeDense;     // ModeRule's decision for this tick's policy output
  bool latched = false;      // a waypoint is latched after this tick
  bool latched_now = false;  // it was latched on this tick
  bool shortened = false;    // the latched waypoint is a shortened prediction
  Pose waypoint;             // the latched waypoint (also on the tick that releases it)
  ReleaseReason release = ReleaseReason::kNone;
  LatchRejection rejection = LatchRejection::kNone;
  SegmentCheck check;            // the unsafe check behind a rejection, shortening or kUnsafe
  std::string detail;            // why, for kInvalidWaypoint, kCheckFailed, kInvalidInput, and for
                                 // kUnsafe when the re-check itself failed
  int segment_ticks = 0;         // ticks since latching, the latching tick being 1; 0 if none
  double segment_seconds = 0.0;  // clock time since latching
};

struct TickResult {
  Command command;
  StepEvent event;
};

// Copyable: a copy is a snapshot of the machine's state, sharing its clock and
// checker (LiveLoop assigns one back to undo a tick); copying allocates nothing.
class HYDRA_API ModeMachine {
 public:
  // `clock` must outlive the machine; `checker` may be null (no collision or
  // workspace checks) and must outlive it otherwise. kInvalidArgument for bad
  // controller/mode-rule parameters or a non-positive, non-finite timeout.
  static Status Create(const ModeMachineConfig& config, ControlClock* clock,
                       const SegmentChecker* checker, std::unique_ptr<ModeMachine>* out);

  Status Tick(const PolicyOutput& policy, const Pose& current, TickResult* out);

  // Forget any latched waypoint and the mode rule's history (new episode).
  void Reset();

  bool latched() const { return latched_; }

 private:
  ModeMachine() = default;
  Status Fail(const Status& error, TickResult* out);
  void TryLatch(const PolicyOutput& policy, const Pose& current, double now, StepEvent* event);
  // Whether `target` may be latched from `current`; may shorten it.
  bool Admit(const Pose& current, Pose* target, StepEvent* event) const;
  Status CheckControllerPath(const Pose& current, const Pose& target, PosePath* path,
                             SegmentCheck* check) const;

  ModeMachineConfig config_;
  WaypointController controller_;
  ModeRule rule_;
  ControlClock* clock_ = nullptr;
  const SegmentChecker* checker_ = nullptr;

  bool latched_ = false;
  Pose waypoint_;
  double latch_time_ = 0.0;
  int segment_ticks_ = 0;
  bool has_last_time_ = false;
  double last_time_ = 0.0;
};

}  // namespace hydra
