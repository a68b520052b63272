#include "sim/closed_loop.h"

#include <algorithm>
#include <chrono>
#include <string>

namespace hydra::sim {
namespace {

double Seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// What a command asks of the sim: a hold keeps pose and gripper.
std::array<double, kActionDim> SimAction(const Command& command, const Observation& obs) {
  std::array<double, kActionDim> action{};
  if (command.source == CommandSource::kHold) {
    action[6] = obs.gripper;
    return action;
  }
  const int n = std::min(command.action_dim, kActionDim);
  for (int i = 0; i < n; ++i) action[i] = command.action[i];
  return action;
}

void Count(const StepEvent& e, const Command& c, EpisodeResult* r) {
  ++r->ticks;
  r->dense_ticks += c.source == CommandSource::kDense;
  r->waypoint_ticks += c.source == CommandSource::kWaypoint;
  r->hold_ticks += c.source == CommandSource::kHold;
  r->latches += e.latched_now;
  r->reached += e.release == ReleaseReason::kReached;
  r->timeouts += e.release == ReleaseReason::kTimeout;
  r->unsafe_releases += e.release == ReleaseReason::kUnsafe;
  switch (e.rejection) {
    case LatchRejection::kCollision:
    case LatchRejection::kStartsInContact:
    case LatchRejection::kOutsideWorkspace:
    case LatchRejection::kCheckFailed:
      ++r->unsafe_rejections;
      break;
    default:
      break;
  }
}

}  // namespace

Status ClosedLoop::Create(Policy* policy, TaskEnv* env, const ClosedLoopOptions& options,
                          std::unique_ptr<ClosedLoop>* out) {
  std::unique_ptr<ClosedLoop> loop(new ClosedLoop());
  loop->policy_ = policy;
  loop->env_ = env;
  loop->object_.assign(static_cast<size_t>(env->ObjectDim()), 0.f);
  const struct {
    const char* name;
    float* data;
    int dim;
  } offered[] = {{"ee_position", loop->position_.data(), 3},
                 {"ee_orientation", loop->orientation_.data(), 4},
                 {"gripper_pos", &loop->gripper_, 1},
                 {"object", loop->object_.data(), env->ObjectDim()}};
  std::string problems;
  for (const InputSpec& in : policy->inputs()) {
    if (in.kind == InputSpec::Kind::kImage) {
      problems += " camera '" + in.name + "' (the sim gives low-dim observations only);";
      continue;
    }
    const auto* match = std::find_if(std::begin(offered), std::end(offered),
                                     [&](const auto& o) { return in.name == o.name; });
    if (match == std::end(offered)) {
      problems += " '" + in.name + "' (the sim gives ee_position, ee_orientation, gripper_pos, " +
                  "object);";
    } else if (in.shape.size() != 1 || in.shape[0] != match->dim) {
      problems += " '" + in.name + "' of size " +
                  std::to_string(in.shape.empty() ? 0 : in.shape[0]) + " (task '" + env->name() +
                  "' gives " + std::to_string(match->dim) + ");";
    } else {
      loop->inputs_.SetLowDim(match->name, match->data, match->dim);
    }
  }
  if (!problems.empty()) {
    problems.pop_back();
    return Status(StatusCode::kInvalidArgument,
                  "the policy needs inputs the sim cannot give:" + problems);
  }
  if (options.check_segments) {
    Status s = SegmentChecker::Create(env->scene(), SegmentCheckerOptions{options.margin},
                                      &loop->checker_);
    if (!s.ok()) return s;
  }
  Status s =
      ModeMachine::Create(options.machine, &loop->clock_, loop->checker_.get(), &loop->machine_);
  if (!s.ok()) return s;
  *out = std::move(loop);
  return Status::Ok();
}

void ClosedLoop::Bind(const Observation& obs) {
  for (int i = 0; i < 3; ++i) position_[i] = static_cast<float>(obs.ee.position[i]);
  for (int i = 0; i < 4; ++i) orientation_[i] = static_cast<float>(obs.ee.quat_xyzw[i]);
  gripper_ = static_cast<float>(obs.gripper);
  for (size_t i = 0; i < object_.size(); ++i) object_[i] = static_cast<float>(obs.object[i]);
}

Status ClosedLoop::RunEpisode(uint64_t seed, const Perturbation& perturbation, EpisodeResult* out,
                              const TickObserver& observer) {
  using Clock = std::chrono::steady_clock;
  EpisodeResult r;
  r.seed = seed;
  env_->Reset(seed, perturbation);
  r.unstable = !env_->instability().empty();  // already while the scene settled
  r.instability = env_->instability();
  policy_->Reset();
  machine_->Reset();
  clock_.Set(0.0);
  PolicyOutput output;
  TickResult tick;
  for (int t = 0; t < env_->step_limit() && !r.success && !r.unstable; ++t) {
    const Observation obs = env_->Observe();
    const auto start = Clock::now();
    Bind(obs);
    Status s = policy_->Step(inputs_, &output);
    if (!s.ok()) return Status(s.code(), "tick " + std::to_string(t) + ": " + s.message());
    // A bad output or pose makes the machine command a hold (counted); the
    // episode goes on, as on the robot.
    static_cast<void>(machine_->Tick(output, obs.ee, &tick));
    const double control = Seconds(Clock::now() - start);
    r.control_seconds += control;
    r.max_control_seconds = std::max(r.max_control_seconds, control);
    clock_.Advance(kTickSeconds);
    Count(tick.event, tick.command, &r);
    if (observer) {
      s = observer(TickRecord{t, &obs, &tick});
      if (!s.ok()) return s;
    }
    const auto sim_start = Clock::now();
    s = env_->Step(SimAction(tick.command, obs));
    r.sim_seconds += Seconds(Clock::now() - sim_start);
    if (!s.ok()) return Status(s.code(), "tick " + std::to_string(t) + ": sim: " + s.message());
    if (!env_->instability().empty()) {
      r.unstable = true;
      r.instability = env_->instability();
      break;
    }
    r.success = env_->Success();
  }
  *out = r;
  return Status::Ok();
}

}  // namespace hydra::sim
