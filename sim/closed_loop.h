// ClosedLoop: a policy blob driving a simulated task, the way it drives a
// robot. Each tick:
//   1. the sim state becomes the policy's named low-dim inputs (ee_position,
//      ee_orientation, gripper_pos, object);
//   2. Policy::Step runs (every tick, latched or not: the LSTM state follows
//      the real observations);
//   3. the ModeMachine, with a SegmentChecker on the task's scene, turns the
//      output into a command (dense action, waypoint controller action, or
//      hold);
//   4. the sim steps with the command (a hold sends a zero delta and keeps
//      the gripper where it is).
// The episode ends on success or at the task's step limit, or fails at once
// when the physics turns unstable (TaskEnv::instability()): MuJoCo has reset
// its state, so nothing after that tick is the task.
//
// Error contract: nothing throws. Create() fails naming any policy input the
// sim cannot give (cameras; unknown or mis-sized low-dim inputs). A policy
// step or sim step error ends RunEpisode() with that status, naming the tick.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "hydra/mode_machine.h"
#include "hydra/policy.h"
#include "hydra/segment_checker.h"
#include "sim/task_env.h"

namespace hydra::sim {

struct ClosedLoopOptions {
  ModeMachineConfig machine;   // RealRobot() controller, 5 s timeout by default
  bool check_segments = true;  // SegmentChecker on the task's scene
  double margin = 0.0;         // checker safety margin (m)
};

struct EpisodeResult {
  uint64_t seed = 0;
  bool success = false;
  bool unstable = false;  // ended by a physics instability (never a success)
  std::string instability;
  int ticks = 0;
  int dense_ticks = 0, waypoint_ticks = 0, hold_ticks = 0;
  int latches = 0;
  int reached = 0, timeouts = 0, unsafe_releases = 0;
  int unsafe_rejections = 0;     // collision, starts in contact, outside workspace, check failed
  double control_seconds = 0.0;  // Policy::Step + ModeMachine::Tick, summed over ticks
  double sim_seconds = 0.0;      // TaskEnv::Step, summed
  double max_control_seconds = 0.0;
};

// What one tick did, for a per-tick log (io/event_json.h lines).
struct TickRecord {
  int tick = 0;
  const Observation* observation = nullptr;  // before the step
  const TickResult* result = nullptr;
};
using TickObserver = std::function<Status(const TickRecord&)>;

class ClosedLoop {
 public:
  // `policy` and `env` must outlive the loop.
  static Status Create(Policy* policy, TaskEnv* env, const ClosedLoopOptions& options,
                       std::unique_ptr<ClosedLoop>* out);

  // One episode from Reset(seed, perturbation); `observer` (optional) sees
  // every tick.
  Status RunEpisode(uint64_t seed, const Perturbation& perturbation, EpisodeResult* out,
                    const TickObserver& observer = nullptr);

 private:
  ClosedLoop() = default;
  void Bind(const Observation& obs);

  Policy* policy_ = nullptr;
  TaskEnv* env_ = nullptr;
  std::unique_ptr<SegmentChecker> checker_;
  ManualClock clock_;
  std::unique_ptr<ModeMachine> machine_;
  InputMap inputs_;
  // The float inputs, refreshed each tick; InputMap views point at them.
  std::array<float, 3> position_{};
  std::array<float, 4> orientation_{};
  float gripper_ = 0.f;
  std::vector<float> object_;
};

}  // namespace hydra::sim
