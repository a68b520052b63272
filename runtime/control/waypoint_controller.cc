#include "hydra/waypoint_controller.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "control/quaternion.h"

namespace hydra {
namespace {

// Scales v uniformly so that max|v_i| <= limit.
void ClipMaxAbs(double limit, double* v) {
  const double m = std::max({std::fabs(v[0]), std::fabs(v[1]), std::fabs(v[2])});
  if (m > limit) {
    const double k = limit / m;
    for (int i = 0; i < 3; ++i) v[i] *= k;
  }
}

double Distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1], dz = b[2] - a[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

Status CheckPositive(const char* name, double v) {
  if (std::isfinite(v) && v > 0.0) return Status::Ok();
  return Status(StatusCode::kInvalidArgument, std::string("waypoint controller: ") + name +
                                                  " must be finite and > 0, got " +
                                                  std::to_string(v));
}

}  // namespace

WaypointControllerParams WaypointControllerParams::RealRobot() { return {}; }

WaypointControllerParams WaypointControllerParams::Sim() {
  WaypointControllerParams p;
  p.max_pos_step = 0.05;
  p.max_rot_step = 0.5;
  p.normalized_output = true;
  p.pos_scale = 0.05;
  p.rot_scale = 0.5;
  return p;
}

Status WaypointController::Create(const WaypointControllerParams& params, WaypointController* out) {
  const std::pair<const char*, double> checks[] = {
      {"max_pos_step", params.max_pos_step},   {"max_rot_step", params.max_rot_step},
      {"pos_tolerance", params.pos_tolerance}, {"rot_tolerance", params.rot_tolerance},
      {"pos_scale", params.pos_scale},         {"rot_scale", params.rot_scale}};
  for (const auto& [name, value] : checks) {
    Status s = CheckPositive(name, value);
    if (!s.ok()) return s;
  }
  out->params_ = params;
  return Status::Ok();
}

Status WaypointController::Step(const Pose& current, const Pose& target,
                                ControllerStep* out) const {
  Status s = ValidatePose(current, "current");
  if (s.ok()) s = ValidatePose(target, "target");
  if (!s.ok()) return s;
  const Pose c = Normalized(current);
  const Pose t = Normalized(target);
  const WaypointControllerParams& p = params_;

  ControllerStep step;
  double* dpos = step.action.data();
  double* drot = step.action.data() + 3;
  step.position_error = Distance(c.position, t.position);
  const double pos_k =
      step.position_error > p.max_pos_step ? p.max_pos_step / step.position_error : 1.0;
  for (int i = 0; i < 3; ++i) dpos[i] = (t.position[i] - c.position[i]) * pos_k;

  step.angle_error = quat::AngleBetween(c.quat_xyzw, t.quat_xyzw);
  const double frac = step.angle_error > p.max_rot_step ? p.max_rot_step / step.angle_error : 1.0;
  const quat::Quat goal = quat::Slerp(c.quat_xyzw, t.quat_xyzw, frac);
  const quat::Vec3 rpy = quat::ToRpy(quat::Multiply(goal, quat::Conjugate(c.quat_xyzw)));
  for (int i = 0; i < 3; ++i) drot[i] = rpy[i];

  ClipMaxAbs(p.max_pos_step, dpos);  // a no-op after clip_norm; kept as the spec's bound
  ClipMaxAbs(p.max_rot_step, drot);
  step.reached = step.position_error < p.pos_tolerance && step.angle_error < p.rot_tolerance;
  if (p.normalized_output) {
    for (int i = 0; i < 3; ++i) {
      dpos[i] /= p.pos_scale;
      drot[i] /= p.rot_scale;
    }
  }
  *out = step;
  return Status::Ok();
}

Status WaypointController::Path(const Pose& current, const Pose& target, PosePath* out) const {
  Status s = ValidatePose(current, "current");
  if (s.ok()) s = ValidatePose(target, "target");
  if (!s.ok()) return s;
  const Pose c = Normalized(current);
  const Pose t = Normalized(target);
  const double dist = Distance(c.position, t.position);
  const double angle = quat::AngleBetween(c.quat_xyzw, t.quat_xyzw);
  // Ticks each component needs; tick k puts it min(k * step, total) along its way.
  const double pos_ticks = dist > 0.0 ? std::ceil(dist / params_.max_pos_step) : 0.0;
  const double rot_ticks = angle > 0.0 ? std::ceil(angle / params_.max_rot_step) : 0.0;
  const double first_done = std::min(pos_ticks, rot_ticks);
  const double last_done = std::max(pos_ticks, rot_ticks);
  auto after_ticks = [&](double k) {
    Pose pose = c;
    if (dist > 0.0) {
      const double f = std::min(k * params_.max_pos_step, dist) / dist;
      for (int i = 0; i < 3; ++i) pose.position[i] += f * (t.position[i] - c.position[i]);
    }
    if (angle > 0.0) {
      const double f = std::min(k * params_.max_rot_step, angle) / angle;
      pose.quat_xyzw = quat::Slerp(c.quat_xyzw, t.quat_xyzw, f);
    }
    return pose;
  };

  PosePath path;
  path.poses[path.size++] = c;
  if (first_done >= 2.0) path.poses[path.size++] = after_ticks(first_done - 1.0);
  if (first_done >= 1.0 && first_done < last_done)
    path.poses[path.size++] = after_ticks(first_done);
  path.poses[path.size++] = t;
  *out = path;
  return Status::Ok();
}

}  // namespace hydra
