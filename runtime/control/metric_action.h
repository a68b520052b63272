// The pose reached when an arm executes a metric delta action exactly:
// position += dpos, orientation = euler(drot) (x) current (world frame), as
// the authors' env applies it. Used to close the loop in tests and benches.
#pragma once

#include "control/quaternion.h"
#include "hydra/pose.h"

namespace hydra {

// `action`: dpos (m) then roll-pitch-yaw (rad), 6 values.
inline Pose ApplyMetricAction(const Pose& p, const double* action) {
  Pose next = p;
  for (int i = 0; i < 3; ++i) next.position[i] += action[i];
  next.quat_xyzw = quat::Normalized(
      quat::Multiply(quat::FromRpy({action[3], action[4], action[5]}), p.quat_xyzw));
  return next;
}

}  // namespace hydra
