// Pose: an end-effector pose (position in metres, unit quaternion xyzw), and a
// piecewise path of poses. Quaternions are xyzw everywhere in hydra-rt.
#pragma once

#include <array>

#include "hydra/export.h"
#include "hydra/status.h"

namespace hydra {

struct Pose {
  std::array<double, 3> position{};
  std::array<double, 4> quat_xyzw{0.0, 0.0, 0.0, 1.0};
};

// A quaternion is accepted as unit when | |q| - 1 | <= this; accepted
// quaternions are renormalized before use.
constexpr double kUnitQuatTolerance = 1e-3;

// Ok when every component is finite and the quaternion is unit (above);
// otherwise kInvalidArgument naming `what` and the offending value.
HYDRA_API Status ValidatePose(const Pose& pose, const char* what);

// The pose with its quaternion renormalized. Call on validated poses only.
HYDRA_API Pose Normalized(const Pose& pose);

// Consecutive poses joined by pieces that move the position on a straight line
// and the orientation on the shortest SO(3) geodesic, both at constant rate
// over the piece. A path has at least two poses (equal poses: no motion).
struct PosePath {
  static constexpr int kMaxPoses = 4;
  std::array<Pose, kMaxPoses> poses{};
  int size = 0;
};

}  // namespace hydra
