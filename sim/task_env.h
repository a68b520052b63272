// TaskEnv: one MuJoCo task for closed-loop evaluation of HYDRA policies: a
// free-floating parallel gripper driven by end-effector delta commands in the
// runtime's action space, the objects of the task, a seeded initial state, a
// success test and a step limit.
//
// Control tick: 10 Hz (kTickSeconds). The action is the real robot's layout,
// [dpos xyz (m, world frame), drot roll pitch yaw (rad, world-frame delta, the
// WaypointController's convention), gripper (0 open .. 1 closed)]; the gripper
// target pose moves by the delta each tick and the physics tracks it.
//
// Observation keys (the names the policy's low-dim inputs use):
//   ee_position (3), ee_orientation (4, xyzw), gripper_pos (1, 0 open .. 1
//   closed), object (task-specific, ObjectDim()).
//
// Error contract: nothing throws. Step() refuses a non-finite action
// (kInvalidArgument naming the dim) and leaves the state untouched. A
// physics instability (MuJoCo found a bad qpos / qvel / qacc and reset its
// state, mjWARN_BADQPOS and the like) is not an error of the call: instability()
// names it from then until the next Reset, and the episode is void.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hydra/pose.h"
#include "hydra/scene.h"
#include "hydra/status.h"

namespace hydra::sim {

constexpr double kTickSeconds = 0.1;
constexpr int kActionDim = 7;

// "transport": pick a block, carry it far, place it in a bin.
// "insert":    pick a square nut, carry it, put it over a post (few mm clearance).
std::vector<std::string> TaskNames();

struct Observation {
  Pose ee;                     // the controlled point of the gripper
  double gripper = 0.0;        // 0 open .. 1 closed
  std::vector<double> object;  // task-specific object state, ObjectDim() values
};

struct Perturbation {
  double action_noise_std = 0.0;          // Gaussian noise added to dpos (m) each tick
  int push_tick = -1;                     // on this tick (>= 0) the object gets a push
  std::array<double, 3> push_velocity{};  // m/s added to the object's velocity
};

class TaskEnv {
 public:
  virtual ~TaskEnv() = default;

  // kInvalidArgument naming the task if unknown; kUnsupported (MuJoCo's message) if MuJoCo
  // cannot compile the model or allocate its data.
  static Status Create(const std::string& task, std::unique_ptr<TaskEnv>* out);

  virtual const std::string& name() const = 0;
  virtual int ObjectDim() const = 0;
  virtual int step_limit() const = 0;  // ticks per episode

  // Seeded initial state (object and gripper placement); the perturbation
  // applies to this episode. Same seed -> bitwise-same episode for the same
  // actions.
  virtual void Reset(uint64_t seed, const Perturbation& perturbation = {}) = 0;
  virtual Observation Observe() const = 0;
  virtual Status Step(const std::array<double, kActionDim>& action) = 0;
  virtual bool Success() const = 0;
  virtual int tick() const = 0;  // ticks since Reset
  // Empty while the physics is sound; else what went wrong and on which tick.
  virtual const std::string& instability() const = 0;

  // The task's static geometry (table, bin walls, post, ...) and the gripper,
  // for a SegmentChecker: the same shapes the physics collides with.
  virtual const Scene& scene() const = 0;
};

}  // namespace hydra::sim
