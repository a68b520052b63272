// GripperEnv: the TaskEnv every task shares. One MuJoCo model per task:
//
//   table      a box whose top is the plane z = 0 (world frame, metres)
//   hand       the free-floating gripper: a free body welded to a mocap target
//              that the action moves; its frame is the end-effector frame,
//              origin at the controlled point between the fingertips, local z
//              along the fingers (pointing down: quat = Rz(yaw)·Rx(pi), xyzw
//              [cos(yaw/2), sin(yaw/2), 0, 0]), fingers closing along local y.
//              Gravity-compensated; the fingers are force-limited position
//              servos, so grasps hold by contact and friction.
//   object     the task's one free body (block, nut)
//   fixture    the task's static geometry (bin, post), placed per seed
//
// Observation `object` (kObjectDim = 17): object position (3), object quat
// xyzw (4, continuous in time, not sign-canonicalized), fixture position (3,
// its base on the table), fixture yaw (1, rad), then object - ee position (3)
// and fixture - ee position (3) (the relative vectors robosuite's object
// states also carry: a small network reads them off directly).
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "sim/mjcf.h"
#include "sim/rng.h"
#include "sim/task_env.h"

namespace hydra::sim {

constexpr int kObjectDim = 17;
constexpr double kPhysicsStep = 0.002;                                          // s
constexpr int kSubsteps = static_cast<int>(kTickSeconds / kPhysicsStep + 0.5);  // per tick
constexpr double kFingerTravel = 0.045;  // m per finger: aperture 0 (closed) .. 0.09 (open)
constexpr double kFingerForce = 15.0;    // N, each finger's force limit
// The mocap target never leads the hand by more than this (no wind-up when
// the gripper is blocked), nor leaves kTargetBox.
constexpr double kMaxTargetLead = 0.05;  // m
constexpr Workspace kTargetBox{{0.05, -0.6, 0.0}, {0.95, 0.6, 0.6}};
// The controlled point's workspace for the scene (a SegmentChecker's box).
constexpr Workspace kWorkspace{{0.1, -0.55, 0.002}, {0.9, 0.55, 0.5}};

// The gripper's boxes in the end-effector frame (fingers fully open).
std::vector<BoxGeom> GripperBoxes(double finger_opening);

struct Placement {
  std::array<double, 3> object_position{};
  double object_yaw = 0.0;
  std::array<double, 3> fixture_position{};
  double fixture_yaw = 0.0;
  std::array<double, 3> gripper_position{};
  double gripper_yaw = 0.0;
};

// Both tasks' gripper start: above the middle of the table, pointing down,
// a random yaw (drawn after the task's own placement).
void PlaceGripperStart(Rng* rng, Placement* p);

struct TaskState {
  std::array<double, 3> object_position{};
  std::array<double, 4> object_quat_xyzw{};
  std::array<double, 3> fixture_position{};
  double fixture_yaw = 0.0;
  double gripper = 0.0;  // 0 open .. 1 closed
};

struct TaskSpec {
  std::string name;
  int step_limit = 0;
  std::vector<BoxGeom> object_boxes;   // the free body's geoms
  std::string object_geom_extra;       // MJCF attributes for them (friction, density)
  std::vector<BoxGeom> fixture_boxes;  // the static geometry (obstacles in the scene)
  std::function<Placement(Rng*)> place;
  std::function<bool(const TaskState&)> success;
};

TaskSpec TransportSpec();
TaskSpec InsertSpec();

class GripperEnv final : public TaskEnv {
 public:
  static Status Create(TaskSpec spec, std::unique_ptr<TaskEnv>* out);
  ~GripperEnv() override;

  const std::string& name() const override { return spec_.name; }
  int ObjectDim() const override { return kObjectDim; }
  int step_limit() const override { return spec_.step_limit; }
  void Reset(uint64_t seed, const Perturbation& perturbation = {}) override;
  Observation Observe() const override;
  Status Step(const std::array<double, kActionDim>& action) override;
  bool Success() const override;
  int tick() const override { return tick_; }
  const std::string& instability() const override { return instability_; }
  const Scene& scene() const override { return scene_; }

 private:
  explicit GripperEnv(TaskSpec spec) : spec_(std::move(spec)) {}
  std::string ModelXml() const;
  TaskState State() const;
  void SetMocap(int body, const std::array<double, 3>& pos, const std::array<double, 4>& quat_xyzw);
  void CheckStability();

  TaskSpec spec_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  int hand_qpos_ = 0, object_qpos_ = 0, object_qvel_ = 0, finger_l_qpos_ = 0, finger_r_qpos_ = 0;
  int hand_body_ = 0, target_body_ = 0, fixture_body_ = 0;
  int finger_l_act_ = 0, finger_r_act_ = 0;
  Scene scene_;
  Rng noise_;
  Perturbation perturbation_;
  std::array<double, 3> target_pos_{};
  std::array<double, 4> target_quat_{0, 0, 0, 1};  // xyzw
  double fixture_yaw_ = 0.0;
  int tick_ = 0;
  std::string instability_;
};

}  // namespace hydra::sim
