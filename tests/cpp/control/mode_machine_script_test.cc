// A scripted 40-tick episode through every ModeMachine path, against the exact
// expected Command / StepEvent sequence. The arm tracks commands perfectly and
// is teleported where the script says; the clock runs at 10 Hz; timeout 1 s.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "hydra/mode_machine.h"
#include "machine_helpers.h"
#include "scene_builders.h"

namespace hydra {
namespace {

using testing::AboutZ;
using testing::Apply;
using testing::At;
using testing::Box;
using testing::CubeGripperScene;
using testing::Output;

constexpr int S = kModeSparse;
constexpr int D = kModeDense;

struct ScriptTick {
  int mode;
  Pose waypoint;
  std::array<float, 6> dense_motion{};
  std::optional<Pose> teleport{};  // the arm is moved here before the tick
  bool no_waypoint = false;
  bool bad_state = false;
};

struct Expected {
  CommandSource source;
  int mode;
  bool latched, latched_now;
  ReleaseReason release;
  LatchRejection rejection;
  int segment_ticks;
  std::array<double, 6> motion;
};

TEST(ModeMachineScript, FortyTicksProduceTheExpectedCommandsAndEvents) {
  Scene scene = CubeGripperScene();
  scene.obstacles.push_back(Box("wall", 0.01, 1.0, 1.0, At(0.5, 0, 0.3)));
  scene.workspace = Workspace{{-1, -1, 0}, {1, 1, 0.6}};
  std::unique_ptr<SegmentChecker> checker;
  ASSERT_TRUE(SegmentChecker::Create(scene, SegmentCheckerOptions{0.005}, &checker).ok());
  ManualClock clock;
  ModeMachineConfig config;
  config.timeout_s = 1.0;
  std::unique_ptr<ModeMachine> machine;
  ASSERT_TRUE(ModeMachine::Create(config, &clock, checker.get(), &machine).ok());

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto yaw = AboutZ(0.5);
  const Pose junk = At(5, 5, 5);
  const std::array<float, 6> step_x = {0.01f, 0, 0, 0, 0, 0};
  std::vector<ScriptTick> script = {
      {D, junk, step_x},  // 1-3: dense moves +x
      {D, junk, step_x},
      {D, junk, step_x},
      {S, At(0.03, 0.1, 0.3)},  // 4: latch W1 (+y 0.1 m)
      {D, junk},                // 5-7: policy ignored
      {S, At(-1, 0, 0.3)},
      {D, junk},
      {S, At(1.0, 0.1, 0.3)},    // 8: reached; no latch this tick
      {S, At(1.0, 0.1, 0.3)},    // 9: through the wall
      {S, At(0.03, 0.1, 0.8)},   // 10: above the workspace
      {S, At(0.03, nan, 0.3)},   // 11: not a number
      {S, At(0.03, -0.2, 0.3)},  // 12: latch W4, 0.3 m: times out
      {S, junk},
      {D, junk},
      {S, junk},
      {D, junk},
      {S, junk},  // 13-21: following
      {D, junk},
      {S, junk},
      {D, junk},
      {S, junk},
      {S, At(0.03, -0.15, 0.3)},  // 22: timeout at segment tick 11
      {D, junk},                  // 23-24
      {D, junk},
      {S, At(0.03, -0.15, 0.3, yaw)},            // 25: latch a 0.5 rad turn
      {D, junk},                                 // 26
      {D, junk},                                 // 27: reached
      {S, At(0.03, -0.15, 0.3, yaw)},            // 28: latched already reached
      {S, At(0.03, -0.15, 0.4, yaw)},            // 29: latch W7 (+z 0.1 m)
      {S, junk},                                 // 30
      {S, junk, {}, At(0.8, -0.15, 0.35, yaw)},  // 31: pushed behind the wall
      {S, At(0.9, -0.15, 0.35, yaw)},            // 32: latch W8 (+x 0.1 m)
      {D, junk},
      {D, junk},
      {D, junk},                                  // 33-35
      {D, junk},                                  // 36: reached
      {D, junk, {}, std::nullopt, false, true},   // 37: state is NaN
      {S, junk, {}, std::nullopt, true},          // 38: no waypoint head
      {S, At(0.3, 0, 0.3), {}, At(0.5, 0, 0.3)},  // 39: arm inside the wall
      {D, junk},                                  // 40
  };
  ASSERT_EQ(script.size(), 40u);

  using CS = CommandSource;
  using RR = ReleaseReason;
  using LR = LatchRejection;
  const std::array<double, 6> none = {0, 0, 0, 0, 0, 0};
  const std::array<double, 6> dx = {0.01, 0, 0, 0, 0, 0};
  const std::array<double, 6> py = {0, 0.025, 0, 0, 0, 0}, ny = {0, -0.025, 0, 0, 0, 0};
  const std::array<double, 6> pz = {0, 0, 0.025, 0, 0, 0}, px = {0.025, 0, 0, 0, 0, 0};
  const std::array<double, 6> turn = {0, 0, 0, 0, 0, 0.25};
  const std::vector<Expected> expected = {
      {CS::kDense, D, false, false, RR::kNone, LR::kNone, 0, dx},  // 1
      {CS::kDense, D, false, false, RR::kNone, LR::kNone, 0, dx},
      {CS::kDense, D, false, false, RR::kNone, LR::kNone, 0, dx},
      {CS::kWaypoint, S, true, true, RR::kNone, LR::kNone, 1, py},  // 4
      {CS::kWaypoint, D, true, false, RR::kNone, LR::kNone, 2, py},
      {CS::kWaypoint, S, true, false, RR::kNone, LR::kNone, 3, py},
      {CS::kWaypoint, D, true, false, RR::kNone, LR::kNone, 4, py},
      {CS::kDense, S, false, false, RR::kReached, LR::kNone, 5, none},  // 8
      {CS::kDense, S, false, false, RR::kNone, LR::kCollision, 0, none},
      {CS::kDense, S, false, false, RR::kNone, LR::kOutsideWorkspace, 0, none},
      {CS::kDense, S, false, false, RR::kNone, LR::kInvalidWaypoint, 0, none},
      {CS::kWaypoint, S, true, true, RR::kNone, LR::kNone, 1, ny},  // 12
      {CS::kWaypoint, S, true, false, RR::kNone, LR::kNone, 2, ny},
      {CS::kWaypoint, D, true, false, RR::kNone, LR::kNone, 3, ny},
      {CS::kWaypoint, S, true, false, RR::kNone, LR::kNone, 4, ny},
      {CS::kWaypoint, D, true, false, RR::kNone, LR::kNone, 5, ny},
      {CS::kWaypoint, S, true, false, RR::kNone, LR::kNone, 6, ny},
      {CS::kWaypoint, D, true, false, RR::kNone, LR::kNone, 7, ny},
      {CS::kWaypoint, S, true, false, RR::kNone, LR::kNone, 8, ny},
      {CS::kWaypoint, D, true, false, RR::kNone, LR::kNone, 9, ny},
      {CS::kWaypoint, S, true, false, RR::kNone, LR::kNone, 10, ny},
      {CS::kDense, S, false, false, RR::kTimeout, LR::kNone, 11, none},  // 22
      {CS::kDense, D, false, false, RR::kNone, LR::kNone, 0, none},
      {CS::kDense, D, false, false, RR::kNone, LR::kNone, 0, none},
      {CS::kWaypoint, S, true, true, RR::kNone, LR::kNone, 1, turn},  // 25
      {CS::kWaypoint, D, true, false, RR::kNone, LR::kNone, 2, turn},
      {CS::kDense, D, false, false, RR::kReached, LR::kNone, 3, none},
      {CS::kDense, S, false, true, RR::kReached, LR::kNone, 1, none},  // 28
      {CS::kWaypoint, S, true, true, RR::kNone, LR::kNone, 1, pz},     // 29
      {CS::kWaypoint, S, true, false, RR::kNone, LR::kNone, 2, pz},
      {CS::kDense, S, false, false, RR::kUnsafe, LR::kNone, 3, none},  // 31
      {CS::kWaypoint, S, true, true, RR::kNone, LR::kNone, 1, px},     // 32
      {CS::kWaypoint, D, true, false, RR::kNone, LR::kNone, 2, px},
      {CS::kWaypoint, D, true, false, RR::kNone, LR::kNone, 3, px},
      {CS::kWaypoint, D, true, false, RR::kNone, LR::kNone, 4, px},
      {CS::kDense, D, false, false, RR::kReached, LR::kNone, 5, none},  // 36
      {CS::kHold, D, false, false, RR::kNone, LR::kNone, 0, none},      // 37
      {CS::kDense, S, false, false, RR::kNone, LR::kNoWaypoint, 0, none},
      {CS::kDense, S, false, false, RR::kNone, LR::kStartsInContact, 0, none},
      {CS::kDense, D, false, false, RR::kNone, LR::kNone, 0, none},  // 40
  };
  ASSERT_EQ(expected.size(), 40u);

  Pose arm = At(0, 0, 0.3);
  for (size_t i = 0; i < script.size(); ++i) {
    const ScriptTick& in = script[i];
    const Expected& want = expected[i];
    const int tick = static_cast<int>(i) + 1;
    SCOPED_TRACE("tick " + std::to_string(tick));
    if (in.teleport) arm = *in.teleport;
    const float gripper = tick / 100.0f;
    PolicyOutput policy = Output(in.mode, in.waypoint, in.dense_motion, gripper);
    policy.has_waypoint = !in.no_waypoint;
    const Pose state = in.bad_state ? At(nan, 0, 0) : arm;
    TickResult r;
    const Status s = machine->Tick(policy, state, &r);
    EXPECT_EQ(s.ok(), !in.bad_state) << s.message();
    EXPECT_EQ(r.command.source, want.source);
    EXPECT_EQ(r.event.mode, want.mode);
    EXPECT_EQ(r.event.latched, want.latched);
    EXPECT_EQ(r.event.latched_now, want.latched_now);
    EXPECT_EQ(r.event.release, want.release);
    EXPECT_EQ(r.event.rejection, want.rejection);
    EXPECT_EQ(r.event.segment_ticks, want.segment_ticks);
    EXPECT_NEAR(r.event.segment_seconds, 0.1 * std::max(0, want.segment_ticks - 1), 1e-9);
    EXPECT_FALSE(r.event.shortened);
    if (want.source == CS::kHold) {
      EXPECT_EQ(r.command.action_dim, 0);
    } else {
      ASSERT_EQ(r.command.action_dim, 7);
      for (int k = 0; k < 6; ++k) EXPECT_NEAR(r.command.action[k], want.motion[k], 1e-7) << k;
      EXPECT_EQ(r.command.action[6], gripper);
    }
    if (want.latched_now) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(r.event.waypoint.position[k], in.waypoint.position[k], 1e-7);
      }
    }
    if (want.rejection == LR::kCollision || want.rejection == LR::kStartsInContact ||
        want.release == RR::kUnsafe) {
      EXPECT_EQ(r.event.check.obstacle, "wall");
    }
    arm = Apply(arm, r.command);
    clock.Advance(0.1);
  }
}

}  // namespace
}  // namespace hydra
