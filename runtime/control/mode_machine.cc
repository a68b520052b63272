#include "hydra/mode_machine.h"

#include <cmath>
#include <string>

namespace hydra {
namespace {

constexpr double kTimeoutSlack = 1e-9;  // s; see the timeout tick rule in the header
constexpr int kControllerDims = 6;      // dpos xyz, drot rpy

Status CheckPolicyOutput(const PolicyOutput& policy) {
  if (policy.action_dim < kControllerDims || policy.action_dim > kMaxActionDim) {
    return Status(StatusCode::kInvalidArgument,
                  "policy action_dim " + std::to_string(policy.action_dim) + " outside [6, " +
                      std::to_string(kMaxActionDim) + "]");
  }
  for (int i = 0; i < policy.action_dim; ++i) {
    if (!std::isfinite(policy.action[i])) {
      return Status(StatusCode::kInvalidArgument,
                    "policy action[" + std::to_string(i) + "] is not finite");
    }
  }
  if (policy.has_mode &&
      !(std::isfinite(policy.mode_logits[0]) && std::isfinite(policy.mode_logits[1]))) {
    return Status(StatusCode::kInvalidArgument, "policy mode logits are not finite");
  }
  return Status::Ok();
}

Pose WaypointOf(const PolicyOutput& policy) {
  Pose p;
  for (int i = 0; i < 3; ++i) p.position[i] = policy.waypoint_position[i];
  for (int i = 0; i < 4; ++i) p.quat_xyzw[i] = policy.waypoint_quat_xyzw[i];
  return p;
}

LatchRejection RejectionFor(SegmentVerdict verdict) {
  switch (verdict) {
    case SegmentVerdict::kCollision:
      return LatchRejection::kCollision;
    case SegmentVerdict::kStartsInContact:
      return LatchRejection::kStartsInContact;
    case SegmentVerdict::kOutsideWorkspace:
      return LatchRejection::kOutsideWorkspace;
    case SegmentVerdict::kFree:
      break;
  }
  return LatchRejection::kNone;
}

}  // namespace

const char* CommandSourceName(CommandSource source) {
  switch (source) {
    case CommandSource::kDense:
      return "dense";
    case CommandSource::kWaypoint:
      return "waypoint";
    case CommandSource::kHold:
      return "hold";
  }
  return "unknown";
}

const char* ReleaseReasonName(ReleaseReason reason) {
  switch (reason) {
    case ReleaseReason::kNone:
      return "none";
    case ReleaseReason::kReached:
      return "reached";
    case ReleaseReason::kTimeout:
      return "timeout";
    case ReleaseReason::kUnsafe:
      return "unsafe";
    case ReleaseReason::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

const char* LatchRejectionName(LatchRejection rejection) {
  switch (rejection) {
    case LatchRejection::kNone:
      return "none";
    case LatchRejection::kNoWaypoint:
      return "no_waypoint";
    case LatchRejection::kInvalidWaypoint:
      return "invalid_waypoint";
    case LatchRejection::kCollision:
      return "collision";
    case LatchRejection::kStartsInContact:
      return "starts_in_contact";
    case LatchRejection::kOutsideWorkspace:
      return "outside_workspace";
    case LatchRejection::kCheckFailed:
      return "check_failed";
  }
  return "unknown";
}

Status ModeMachine::Create(const ModeMachineConfig& config, ControlClock* clock,
                           const SegmentChecker* checker, std::unique_ptr<ModeMachine>* out) {
  if (clock == nullptr) return Status(StatusCode::kInvalidArgument, "mode machine: no clock");
  if (!std::isfinite(config.timeout_s) || config.timeout_s <= 0.0) {
    return Status(
        StatusCode::kInvalidArgument,
        "mode machine: timeout_s must be finite and > 0, got " + std::to_string(config.timeout_s));
  }
  std::unique_ptr<ModeMachine> m(new ModeMachine());
  Status s = WaypointController::Create(config.controller, &m->controller_);
  if (s.ok()) s = ModeRule::Create(config.mode_rule, &m->rule_);
  if (!s.ok()) return s;
  m->config_ = config;
  m->clock_ = clock;
  m->checker_ = checker;
  *out = std::move(m);
  return Status::Ok();
}

void ModeMachine::Reset() {
  latched_ = false;
  segment_ticks_ = 0;
  has_last_time_ = false;
  rule_.Reset();
}

Status ModeMachine::Fail(const Status& error, TickResult* out) {
  StepEvent& ev = out->event;
  if (latched_) {
    ev.release = ReleaseReason::kInvalidInput;
    ev.waypoint = waypoint_;
    ev.segment_ticks = segment_ticks_;
    latched_ = false;
  }
  ev.latched = false;
  ev.detail = error.message();
  out->command = Command{};  // kHold
  return error;
}

Status ModeMachine::CheckControllerPath(const Pose& current, const Pose& target, PosePath* path,
                                        SegmentCheck* check) const {
  Status s = controller_.Path(current, target, path);
  return s.ok() ? checker_->CheckPath(*path, check) : s;
}

bool ModeMachine::Admit(const Pose& current, Pose* target, StepEvent* ev) const {
  PosePath path;
  Status s = CheckControllerPath(current, *target, &path, &ev->check);
  if (!s.ok()) {
    ev->rejection = LatchRejection::kCheckFailed;
    ev->detail = s.message();
    return false;
  }
  if (ev->check.safe()) return true;
  Pose stop;
  PosePath stop_path;
  SegmentCheck stop_check;
  if (config_.unsafe == UnsafePolicy::kShorten && checker_->StopBefore(path, ev->check, &stop) &&
      CheckControllerPath(current, stop, &stop_path, &stop_check).ok() && stop_check.safe()) {
    *target = stop;
    ev->shortened = true;
    return true;
  }
  ev->rejection = RejectionFor(ev->check.verdict);
  return false;
}

void ModeMachine::TryLatch(const PolicyOutput& policy, const Pose& current, double now,
                           StepEvent* ev) {
  if (!policy.has_waypoint) {
    ev->rejection = LatchRejection::kNoWaypoint;
    return;
  }
  Pose target = WaypointOf(policy);
  Status s = ValidatePose(target, "waypoint");
  if (!s.ok()) {
    ev->rejection = LatchRejection::kInvalidWaypoint;
    ev->detail = s.message();
    return;
  }
  target = Normalized(target);
  if (checker_ != nullptr && !Admit(current, &target, ev)) return;
  latched_ = true;
  waypoint_ = target;
  latch_time_ = now;
  segment_ticks_ = 0;
  ev->latched_now = true;
}

Status ModeMachine::Tick(const PolicyOutput& policy, const Pose& current, TickResult* out) {
  *out = TickResult{};
  StepEvent& ev = out->event;
  const double now = clock_->Now();
  Status s = ValidatePose(current, "current pose");
  if (s.ok()) s = CheckPolicyOutput(policy);
  if (s.ok() && (!std::isfinite(now) || (has_last_time_ && now < last_time_))) {
    s = Status(StatusCode::kInvalidArgument, "control clock read " + std::to_string(now) +
                                                 " after " + std::to_string(last_time_));
  }
  if (!s.ok()) return Fail(s, out);
  has_last_time_ = true;
  last_time_ = now;

  ev.mode = rule_.Decide(policy);
  if (!latched_ && ev.mode == kModeSparse) TryLatch(policy, current, now, &ev);
  if (latched_) {
    ++segment_ticks_;
    ev.segment_ticks = segment_ticks_;
    ev.segment_seconds = now - latch_time_;
    ev.waypoint = waypoint_;
    ControllerStep step;
    s = controller_.Step(current, waypoint_, &step);
    if (!s.ok()) return Fail(s, out);
    if (step.reached) {
      ev.release = ReleaseReason::kReached;
    } else if (now - latch_time_ >= config_.timeout_s - kTimeoutSlack) {
      ev.release = ReleaseReason::kTimeout;
    } else if (!ev.latched_now && config_.recheck_while_following && checker_ != nullptr) {
      PosePath path;
      Status check = CheckControllerPath(current, waypoint_, &path, &ev.check);
      if (!check.ok()) ev.detail = check.message();
      if (!check.ok() || !ev.check.safe()) ev.release = ReleaseReason::kUnsafe;
    }
    if (ev.release == ReleaseReason::kNone) {
      Command& c = out->command;
      c.source = CommandSource::kWaypoint;
      c.action_dim = policy.action_dim;
      for (int i = 0; i < kControllerDims; ++i) c.action[i] = step.action[i];
      for (int i = kControllerDims; i < policy.action_dim; ++i) c.action[i] = policy.action[i];
    } else {
      latched_ = false;
    }
  }
  ev.latched = latched_;
  if (!latched_) {
    Command& c = out->command;
    c.source = CommandSource::kDense;
    c.action_dim = policy.action_dim;
    for (int i = 0; i < policy.action_dim; ++i) c.action[i] = policy.action[i];
  }
  return Status::Ok();
}

}  // namespace hydra
