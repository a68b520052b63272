// WaypointController: the HYDRA authors' linear waypoint controller T
// (muse `wp_dyn`), one call per control tick.
//
// Per tick, from the current pose toward the target:
//   dpos   = clip_norm(target.p - current.p, max_pos_step)
//   angle  = rotation angle between the quaternions, in [0, pi] (sign-invariant)
//   goal   = slerp(current.q, target.q, min(angle, max_rot_step) / angle), shortest path
//   drot   = roll-pitch-yaw of goal ⊗ current⁻¹ (a world-frame delta)
//   dpos, drot are each scaled down uniformly so that max|component| <= the step limit
//   reached = |target.p - current.p| < pos_tolerance and angle < rot_tolerance
// The action is [dpos, drot] in metres and radians, or divided by
// (pos_scale, rot_scale) when normalized_output is set (robosuite's [-1, 1]).
// It equals muse's wp_dyn with fast_dynamics up to muse's 1e-11 epsilons
// (muse tests the clipped position step against the tolerance: the same
// whenever pos_tolerance <= max_pos_step).
// models/waypoint_controller.py is the Python twin; tests hold them to 1e-9.
//
// Error contract: nothing throws. Create() rejects non-finite or non-positive
// parameters; Step() and Path() reject a pose with a non-finite component or a
// quaternion whose norm is off 1 by more than kUnitQuatTolerance
// (kInvalidArgument, naming "current" or "target"), leaving *out untouched.
#pragma once

#include <array>

#include "hydra/export.h"
#include "hydra/pose.h"
#include "hydra/status.h"

namespace hydra {

struct HYDRA_API WaypointControllerParams {
  double max_pos_step = 0.025;    // m per tick
  double max_rot_step = 0.25;     // rad per tick
  double pos_tolerance = 0.0075;  // m
  double rot_tolerance = 0.075;   // rad
  bool normalized_output = false;
  double pos_scale = 0.05;  // m per unit of normalized output
  double rot_scale = 0.5;   // rad per unit of normalized output

  // Polymetis at 10 Hz (muse fast_dynamics): 0.025 m, 0.25 rad, metric.
  static WaypointControllerParams RealRobot();
  // robosuite at 20 Hz: 0.05 m, 0.5 rad, normalized by 0.05 m and 0.5 rad.
  static WaypointControllerParams Sim();
};

struct ControllerStep {
  std::array<double, 6> action{};  // dpos xyz, drot roll pitch yaw
  bool reached = false;
  double position_error = 0.0;  // m
  double angle_error = 0.0;     // rad
};

class HYDRA_API WaypointController {
 public:
  WaypointController() = default;  // RealRobot() parameters

  static Status Create(const WaypointControllerParams& params, WaypointController* out);

  const WaypointControllerParams& params() const { return params_; }

  Status Step(const Pose& current, const Pose& target, ControllerStep* out) const;

  // The path the arm sweeps when it tracks this controller's commands exactly
  // from `current` until it sits on `target`: position and orientation each
  // advance at their own per-tick cap, so while both move the pose follows one
  // straight-line + geodesic piece, then one tick finishes the faster one, then
  // the slower one moves alone. Up to three pieces; SegmentChecker checks them.
  Status Path(const Pose& current, const Pose& target, PosePath* out) const;

 private:
  WaypointControllerParams params_ = WaypointControllerParams::RealRobot();
};

}  // namespace hydra
