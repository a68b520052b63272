// Policy outputs and a perfectly tracking arm for ModeMachine tests.
#pragma once

#include <array>

#include "control/metric_action.h"
#include "hydra/mode_machine.h"
#include "hydra/policy_output.h"
#include "hydra/pose.h"

namespace hydra::testing {

// A 7-d policy output: dense motion, gripper, mode logits (+-2) and a waypoint.
inline PolicyOutput Output(int mode, const Pose& waypoint, const std::array<float, 6>& motion = {},
                           float gripper = 0.5f) {
  PolicyOutput out;
  out.has_mode = true;
  out.mode_logits =
      mode == kModeSparse ? std::array<float, 2>{2.f, -2.f} : std::array<float, 2>{-2.f, 2.f};
  out.action_dim = 7;
  for (int i = 0; i < 6; ++i) out.action[i] = motion[i];
  out.action[6] = gripper;
  out.has_waypoint = true;
  for (int i = 0; i < 3; ++i) out.waypoint_position[i] = static_cast<float>(waypoint.position[i]);
  for (int i = 0; i < 4; ++i) out.waypoint_quat_xyzw[i] = static_cast<float>(waypoint.quat_xyzw[i]);
  return out;
}

// The pose after the arm executes a metric command exactly (kHold: unchanged).
inline Pose Apply(const Pose& p, const Command& c) {
  return c.source == CommandSource::kHold ? p : ApplyMetricAction(p, c.action.data());
}

}  // namespace hydra::testing
