#include "app/control_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "control/metric_action.h"
#include "control/quaternion.h"
#include "hydra/control_clock.h"
#include "hydra/mode_machine.h"
#include "hydra/scene.h"
#include "hydra/segment_checker.h"

namespace hydra::bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kMargin = 0.005;

double Micros(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

double Mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return sum / v.size();
}

quat::Quat RandomRotation(std::mt19937& rng, double max_angle) {
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> u(0.0, max_angle);
  const double x = n(rng), y = n(rng), z = n(rng);
  const double norm = std::sqrt(x * x + y * y + z * z);
  const double half = 0.5 * u(rng);
  return {x / norm * std::sin(half), y / norm * std::sin(half), z / norm * std::sin(half),
          std::cos(half)};
}

ScenePart BoxPart(const std::string& name, std::array<double, 3> size, const Pose& pose) {
  ScenePart p;
  p.name = name;
  p.shape.type = ShapeType::kBox;
  p.shape.size = size;
  p.pose = pose;
  return p;
}

// A Franka-hand-like gripper (palm and two fingers) among random boxes.
Scene BenchScene(int boxes, std::mt19937& rng) {
  Scene scene;
  scene.gripper = {BoxPart("palm", {0.06, 0.2, 0.06}, {{0, 0, 0.05}, {0, 0, 0, 1}}),
                   BoxPart("finger_l", {0.02, 0.02, 0.05}, {{0, 0.04, 0.0}, {0, 0, 0, 1}}),
                   BoxPart("finger_r", {0.02, 0.02, 0.05}, {{0, -0.04, 0.0}, {0, 0, 0, 1}})};
  std::uniform_real_distribution<double> xy(-1.0, 1.0), z(0.0, 0.5), side(0.05, 0.2);
  for (int i = 0; i < boxes; ++i) {
    scene.obstacles.push_back(BoxPart("box" + std::to_string(i), {side(rng), side(rng), side(rng)},
                                      {{xy(rng), xy(rng), z(rng)}, RandomRotation(rng, M_PI)}));
  }
  scene.workspace = Workspace{{-1.2, -1.2, -0.2}, {1.2, 1.2, 1.0}};
  return scene;
}

Pose RandomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> xy(-1.0, 1.0), z(0.0, 0.6);
  return {{xy(rng), xy(rng), z(rng)}, RandomRotation(rng, M_PI)};
}

// A pose within `reach` metres and 1 rad of `from`.
Pose Near(const Pose& from, double reach, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Pose to = from;
  for (double& c : to.position) c += reach / std::sqrt(3.0) * u(rng);
  to.quat_xyzw = quat::Normalized(quat::Multiply(RandomRotation(rng, 1.0), from.quat_xyzw));
  return to;
}

Pose Apply(const Pose& p, const Command& c) {
  return c.source == CommandSource::kHold ? p : ApplyMetricAction(p, c.action.data());
}

// Ticks a machine through a mixed episode; per-tick microseconds.
Status TimeTicks(const SegmentChecker* checker, int ticks, uint32_t seed,
                 std::vector<double>* micros, int* following) {
  ManualClock clock;
  std::unique_ptr<ModeMachine> machine;
  Status s = ModeMachine::Create(ModeMachineConfig{}, &clock, checker, &machine);
  if (!s.ok()) return s;
  std::mt19937 rng(seed);
  Pose arm = {{0.0, 0.0, 0.8}, {0, 0, 0, 1}};
  PolicyOutput policy;
  policy.has_mode = true;
  policy.has_waypoint = true;
  policy.action_dim = 7;
  *following = 0;
  for (int t = 0; t < ticks; ++t) {
    const bool sparse = t % 20 < 12;  // a sparse stretch, then dense ticks
    policy.mode_logits = sparse ? std::array<float, 2>{1.f, -1.f} : std::array<float, 2>{-1.f, 1.f};
    const Pose w = Near(arm, 0.3, rng);
    for (int i = 0; i < 3; ++i) policy.waypoint_position[i] = static_cast<float>(w.position[i]);
    for (int i = 0; i < 4; ++i) policy.waypoint_quat_xyzw[i] = static_cast<float>(w.quat_xyzw[i]);
    policy.action[6] = 1.f;
    TickResult r;
    const auto t0 = Clock::now();
    s = machine->Tick(policy, arm, &r);
    micros->push_back(Micros(t0, Clock::now()));
    if (!s.ok()) return s;
    *following += r.command.source == CommandSource::kWaypoint ? 1 : 0;
    arm = Apply(arm, r.command);
    if (t % 200 == 199) arm = {{0.0, 0.0, 0.8}, {0, 0, 0, 1}};  // keep the arm in the scene
    clock.Advance(0.1);
  }
  return Status::Ok();
}

}  // namespace

Status RunControlBench(const ControlBenchOptions& options, ControlBenchResult* out) {
  if (options.boxes < 0 || options.checks < 1 || options.ticks < 1) {
    return Status(StatusCode::kInvalidArgument,
                  "control bench: need boxes >= 0, checks and ticks >= 1");
  }
  std::mt19937 rng(options.seed);
  const Scene scene = BenchScene(options.boxes, rng);
  std::unique_ptr<SegmentChecker> checker;
  Status s = SegmentChecker::Create(scene, SegmentCheckerOptions{kMargin}, &checker);
  if (!s.ok()) return s;

  ControlBenchResult r;
  r.boxes = options.boxes;
  r.gripper_parts = static_cast<int>(scene.gripper.size());
  r.margin = kMargin;
  std::vector<double> micros;
  int hits = 0;
  for (int i = 0; i < options.checks; ++i) {
    const Pose from = RandomPose(rng);
    const Pose to = Near(from, 0.5, rng);
    SegmentCheck check;
    const auto t0 = Clock::now();
    s = checker->CheckSegment(from, to, &check);
    micros.push_back(Micros(t0, Clock::now()));
    if (!s.ok()) return s;
    hits += check.safe() ? 0 : 1;
  }
  r.checks = options.checks;
  r.check_us_mean = Mean(micros);
  r.check_us_median = Quantile(micros, 0.5);
  r.check_us_p99 = Quantile(micros, 0.99);
  r.check_hit_fraction = static_cast<double>(hits) / options.checks;

  micros.clear();
  int following = 0;
  s = TimeTicks(checker.get(), options.ticks, options.seed, &micros, &following);
  if (!s.ok()) return s;
  r.ticks = options.ticks;
  r.tick_us_mean = Mean(micros);
  r.tick_us_p99 = Quantile(micros, 0.99);
  r.tick_following_fraction = static_cast<double>(following) / options.ticks;
  micros.clear();
  s = TimeTicks(nullptr, options.ticks, options.seed, &micros, &following);
  if (!s.ok()) return s;
  r.tick_us_mean_no_checker = Mean(micros);
  *out = r;
  return Status::Ok();
}

}  // namespace hydra::bench
