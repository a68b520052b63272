#include "hydra/pose.h"

#include <cmath>
#include <string>

#include "control/quaternion.h"

namespace hydra {

Status ValidatePose(const Pose& pose, const char* what) {
  for (double v : pose.position) {
    if (!std::isfinite(v)) {
      return Status(StatusCode::kInvalidArgument,
                    std::string(what) + ": position is not finite (" + std::to_string(v) + ")");
    }
  }
  for (double v : pose.quat_xyzw) {
    if (!std::isfinite(v)) {
      return Status(StatusCode::kInvalidArgument,
                    std::string(what) + ": quaternion is not finite (" + std::to_string(v) + ")");
    }
  }
  const double norm = quat::Norm(pose.quat_xyzw);
  if (!(std::fabs(norm - 1.0) <= kUnitQuatTolerance)) {
    return Status(
        StatusCode::kInvalidArgument,
        std::string(what) + ": quaternion xyzw is not unit (norm " + std::to_string(norm) + ")");
  }
  return Status::Ok();
}

Pose Normalized(const Pose& pose) { return {pose.position, quat::Normalized(pose.quat_xyzw)}; }

}  // namespace hydra
