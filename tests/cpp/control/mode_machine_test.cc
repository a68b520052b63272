#include "hydra/mode_machine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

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

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class ModeMachineTest : public ::testing::Test {
 protected:
  // A machine on a 10 Hz manual clock; checked against `scene` when given.
  void Build(ModeMachineConfig config = {}, const Scene* scene = nullptr, double margin = 0.0) {
    if (scene != nullptr) {
      ASSERT_TRUE(SegmentChecker::Create(*scene, SegmentCheckerOptions{margin}, &checker_).ok());
    }
    const Status s = ModeMachine::Create(config, &clock_, checker_.get(), &machine_);
    ASSERT_TRUE(s.ok()) << s.message();
  }

  // One tick at the current clock reading, then the clock advances 0.1 s.
  TickResult Tick(const PolicyOutput& policy, const Pose& current) {
    TickResult r;
    const Status s = machine_->Tick(policy, current, &r);
    EXPECT_TRUE(s.ok()) << s.message();
    clock_.Advance(0.1);
    return r;
  }

  // A scene with a 1 cm wall at x = 0.5 and a workspace z <= 0.6.
  static Scene WallScene() {
    Scene scene = CubeGripperScene();
    scene.obstacles.push_back(Box("wall", 0.01, 1.0, 1.0, At(0.5, 0, 0.3)));
    scene.workspace = Workspace{{-1, -1, 0}, {1, 1, 0.6}};
    return scene;
  }

  ManualClock clock_;
  std::unique_ptr<SegmentChecker> checker_;
  std::unique_ptr<ModeMachine> machine_;
};

TEST_F(ModeMachineTest, DenseTicksPassTheActionThrough) {
  Build();
  const PolicyOutput out = Output(kModeDense, At(1, 1, 1), {0.1f, -0.2f, 0.3f, 0, 0, 0.05f}, 0.9f);
  const TickResult r = Tick(out, At(0, 0, 0));
  EXPECT_EQ(r.command.source, CommandSource::kDense);
  ASSERT_EQ(r.command.action_dim, 7);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(r.command.action[i], out.action[i]);
  EXPECT_EQ(r.event.mode, kModeDense);
  EXPECT_FALSE(r.event.latched);
  EXPECT_EQ(r.event.release, ReleaseReason::kNone);
  EXPECT_EQ(r.event.rejection, LatchRejection::kNone);
  EXPECT_EQ(r.event.segment_ticks, 0);
}

TEST_F(ModeMachineTest, SparseLatchesThenFollowsIgnoringThePolicyUntilReached) {
  Build();
  Pose robot = At(0, 0, 0);
  const Pose target = At(0.05, 0, 0);
  TickResult r = Tick(Output(kModeSparse, target, {}, 0.2f), robot);
  EXPECT_EQ(r.command.source, CommandSource::kWaypoint);
  EXPECT_NEAR(r.command.action[0], 0.025, 1e-9);
  EXPECT_EQ(r.command.action[6], 0.2f);  // gripper from the dense head
  EXPECT_TRUE(r.event.latched && r.event.latched_now);
  EXPECT_EQ(r.event.segment_ticks, 1);
  EXPECT_EQ(r.event.segment_seconds, 0.0);
  EXPECT_NEAR(r.event.waypoint.position[0], 0.05, 1e-9);
  robot = Apply(robot, r.command);

  // Dense mode and a different waypoint are ignored while latched.
  r = Tick(Output(kModeDense, At(-1, 0, 0), {0.3f, 0, 0, 0, 0, 0}, 0.7f), robot);
  EXPECT_EQ(r.command.source, CommandSource::kWaypoint);
  EXPECT_NEAR(r.command.action[0], 0.025, 1e-9);
  EXPECT_EQ(r.command.action[6], 0.7f);
  EXPECT_TRUE(r.event.latched);
  EXPECT_FALSE(r.event.latched_now);
  EXPECT_EQ(r.event.mode, kModeDense);
  EXPECT_EQ(r.event.segment_ticks, 2);
  EXPECT_NEAR(r.event.segment_seconds, 0.1, 1e-12);
  robot = Apply(robot, r.command);

  // Reached: released, and this tick runs the dense action; no new latch yet.
  r = Tick(Output(kModeSparse, At(0.3, 0, 0), {0.01f, 0, 0, 0, 0, 0}), robot);
  EXPECT_EQ(r.event.release, ReleaseReason::kReached);
  EXPECT_EQ(r.command.source, CommandSource::kDense);
  EXPECT_EQ(r.command.action[0], 0.01f);
  EXPECT_FALSE(r.event.latched);
  EXPECT_FALSE(r.event.latched_now);
  EXPECT_EQ(r.event.segment_ticks, 3);
  EXPECT_NEAR(r.event.waypoint.position[0], 0.05, 1e-9);
  robot = Apply(robot, r.command);

  // The next sparse tick latches the new waypoint.
  r = Tick(Output(kModeSparse, At(0.3, 0, 0)), robot);
  EXPECT_TRUE(r.event.latched_now);
  EXPECT_EQ(r.event.segment_ticks, 1);
  EXPECT_NEAR(r.event.waypoint.position[0], 0.3, 1e-7);
}

TEST_F(ModeMachineTest, AWaypointAlreadyReachedLatchesAndReleasesOnTheSameTick) {
  Build();
  const TickResult r = Tick(Output(kModeSparse, At(0.001, 0, 0)), At(0, 0, 0));
  EXPECT_TRUE(r.event.latched_now);
  EXPECT_FALSE(r.event.latched);
  EXPECT_EQ(r.event.release, ReleaseReason::kReached);
  EXPECT_EQ(r.command.source, CommandSource::kDense);
  EXPECT_EQ(r.event.segment_ticks, 1);
}

// The timeout tick rule (header): 10 Hz, 5 s -> commands on segment ticks
// 1..50, released on tick 51, for an accumulated and an exact clock.
TEST_F(ModeMachineTest, TimeoutReleasesOnSegmentTick51At10HzAnd5s) {
  for (bool accumulate : {true, false}) {
    Build();
    clock_.Set(3.0);
    const PolicyOutput out = Output(kModeSparse, At(10, 0, 0));  // never reached
    for (int tick = 1; tick <= 51; ++tick) {
      if (!accumulate) clock_.Set(3.0 + 0.1 * (tick - 1));
      const TickResult r = Tick(out, At(0, 0, 0));  // the arm does not move
      EXPECT_EQ(r.event.segment_ticks, tick);
      if (tick <= 50) {
        EXPECT_EQ(r.command.source, CommandSource::kWaypoint) << tick;
        EXPECT_EQ(r.event.release, ReleaseReason::kNone) << tick;
      } else {
        EXPECT_EQ(r.command.source, CommandSource::kDense);
        EXPECT_EQ(r.event.release, ReleaseReason::kTimeout);
        EXPECT_NEAR(r.event.segment_seconds, 5.0, 1e-9);
      }
    }
  }
}

TEST_F(ModeMachineTest, TimeoutSlackIsOneNanosecond) {
  ModeMachineConfig config;
  config.timeout_s = 1.0;
  Build(config);
  const PolicyOutput out = Output(kModeSparse, At(10, 0, 0));
  clock_.Set(0.0);
  TickResult r;
  ASSERT_TRUE(machine_->Tick(out, At(0, 0, 0), &r).ok());
  clock_.Set(1.0 - 2e-9);
  ASSERT_TRUE(machine_->Tick(out, At(0, 0, 0), &r).ok());
  EXPECT_EQ(r.event.release, ReleaseReason::kNone);
  clock_.Set(1.0 - 5e-10);
  ASSERT_TRUE(machine_->Tick(out, At(0, 0, 0), &r).ok());
  EXPECT_EQ(r.event.release, ReleaseReason::kTimeout);
}

TEST_F(ModeMachineTest, TenSecondTimeoutMatchesTheAuthorsHundredSteps) {
  ModeMachineConfig config;
  config.timeout_s = 10.0;
  Build(config);
  const PolicyOutput out = Output(kModeSparse, At(10, 0, 0));
  int released_on = 0;
  for (int tick = 1; tick <= 120 && released_on == 0; ++tick) {
    if (Tick(out, At(0, 0, 0)).event.release == ReleaseReason::kTimeout) released_on = tick;
  }
  EXPECT_EQ(released_on, 101);  // muse: release when waypoint_count > 100
}

TEST_F(ModeMachineTest, UnsafeWaypointsAreNotLatchedAndSayWhy) {
  const Scene scene = WallScene();
  Build({}, &scene);
  const Pose robot = At(0.2, 0, 0.3);
  TickResult r = Tick(Output(kModeSparse, At(0.8, 0, 0.3), {0, 0, 0.01f, 0, 0, 0}), robot);
  EXPECT_EQ(r.event.rejection, LatchRejection::kCollision);
  EXPECT_EQ(r.event.check.obstacle, "wall");
  EXPECT_FALSE(r.event.latched);
  EXPECT_EQ(r.command.source, CommandSource::kDense);
  EXPECT_EQ(r.command.action[2], 0.01f);

  r = Tick(Output(kModeSparse, At(0.2, 0, 0.7)), robot);
  EXPECT_EQ(r.event.rejection, LatchRejection::kOutsideWorkspace);
  EXPECT_EQ(r.event.check.verdict, SegmentVerdict::kOutsideWorkspace);

  r = Tick(Output(kModeSparse, At(0.2, 0, 0.3)), At(0.49, 0, 0.3));  // the cube overlaps the wall
  EXPECT_EQ(r.event.rejection, LatchRejection::kStartsInContact);
  EXPECT_EQ(r.command.source, CommandSource::kDense);

  r = Tick(Output(kModeSparse, At(0.2, 0.2, 0.3)), robot);  // a safe one latches
  EXPECT_TRUE(r.event.latched_now);
  EXPECT_EQ(r.event.rejection, LatchRejection::kNone);
}

TEST_F(ModeMachineTest, ShortenLatchesTheSafePartOfAnUnsafeSegment) {
  const Scene scene = WallScene();
  ModeMachineConfig config;
  config.unsafe = UnsafePolicy::kShorten;
  Build(config, &scene, 0.005);
  TickResult r = Tick(Output(kModeSparse, At(0.8, 0, 0.3)), At(0.2, 0, 0.3));
  EXPECT_TRUE(r.event.latched_now);
  EXPECT_TRUE(r.event.shortened);
  EXPECT_EQ(r.event.rejection, LatchRejection::kNone);
  EXPECT_EQ(r.event.check.verdict, SegmentVerdict::kCollision);  // why it was shortened
  // Inflated cube front (0.015) touches the wall face (0.495) at x = 0.48; back off 5 mm.
  EXPECT_NEAR(r.event.waypoint.position[0], 0.475, 1e-3);
  EXPECT_LT(r.event.waypoint.position[0], 0.48);

  // Nothing to keep when the violation is within the margin of the start.
  Build(config, &scene, 0.005);
  r = Tick(Output(kModeSparse, At(0.8, 0, 0.3)), At(0.478, 0, 0.3));
  EXPECT_FALSE(r.event.latched_now);
  EXPECT_EQ(r.event.rejection, LatchRejection::kCollision);
}

TEST_F(ModeMachineTest, RecheckReleasesWhenThePathFromTheCurrentPoseBecomesUnsafe) {
  const Scene scene = WallScene();
  for (bool recheck : {true, false}) {
    ModeMachineConfig config;
    config.recheck_while_following = recheck;
    Build(config, &scene);
    const PolicyOutput out = Output(kModeSparse, At(0.2, 0.2, 0.3));
    EXPECT_TRUE(Tick(out, At(0.2, 0, 0.3)).event.latched_now);
    // The arm is pushed through to the far side of the wall.
    const TickResult r = Tick(out, At(0.8, 0.1, 0.3));
    if (recheck) {
      EXPECT_EQ(r.event.release, ReleaseReason::kUnsafe);
      EXPECT_EQ(r.event.check.obstacle, "wall");
      EXPECT_EQ(r.command.source, CommandSource::kDense);
    } else {
      EXPECT_TRUE(r.event.latched);
      EXPECT_EQ(r.command.source, CommandSource::kWaypoint);
    }
  }
}

TEST_F(ModeMachineTest, BadOrMissingWaypointsAreSafeRejections) {
  Build();
  const Pose robot = At(0, 0, 0);
  PolicyOutput out = Output(kModeSparse, At(0.1, 0, 0));
  out.waypoint_position[1] = std::numeric_limits<float>::quiet_NaN();
  TickResult r = Tick(out, robot);
  EXPECT_EQ(r.event.rejection, LatchRejection::kInvalidWaypoint);
  EXPECT_NE(r.event.detail.find("waypoint"), std::string::npos) << r.event.detail;
  EXPECT_EQ(r.command.source, CommandSource::kDense);

  out = Output(kModeSparse, At(0.1, 0, 0));
  out.waypoint_quat_xyzw = {0.f, 0.f, 0.5f, 0.5f};
  r = Tick(out, robot);
  EXPECT_EQ(r.event.rejection, LatchRejection::kInvalidWaypoint);
  EXPECT_NE(r.event.detail.find("not unit"), std::string::npos) << r.event.detail;

  out = Output(kModeSparse, At(0.1, 0, 0));
  out.waypoint_position[0] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(Tick(out, robot).event.rejection, LatchRejection::kInvalidWaypoint);

  out.has_waypoint = false;
  r = Tick(out, robot);
  EXPECT_EQ(r.event.rejection, LatchRejection::kNoWaypoint);
  EXPECT_EQ(r.command.source, CommandSource::kDense);
}

TEST_F(ModeMachineTest, BadStateOrPolicyOutputHoldsAndReleases) {
  struct Case {
    const char* what;
    Pose state;
    PolicyOutput policy;
  };
  const PolicyOutput good = Output(kModeSparse, At(1, 0, 0));
  PolicyOutput nan_action = good, nan_logit = good, short_action = good;
  nan_action.action[3] = std::numeric_limits<float>::quiet_NaN();
  nan_logit.mode_logits[1] = std::numeric_limits<float>::infinity();
  short_action.action_dim = 5;
  const Case cases[] = {{"current pose", At(kNaN, 0, 0), good},
                        {"not unit", {{0, 0, 0}, {0, 0, 0, 1.1}}, good},
                        {"action[3]", At(0, 0, 0), nan_action},
                        {"mode logits", At(0, 0, 0), nan_logit},
                        {"action_dim 5", At(0, 0, 0), short_action}};
  for (const Case& c : cases) {
    Build();
    ASSERT_TRUE(Tick(good, At(0, 0, 0)).event.latched);
    TickResult r;
    const Status s = machine_->Tick(c.policy, c.state, &r);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << c.what;
    EXPECT_NE(s.message().find(c.what), std::string::npos) << s.message();
    EXPECT_EQ(r.command.source, CommandSource::kHold);
    EXPECT_EQ(r.command.action_dim, 0);
    EXPECT_EQ(r.event.release, ReleaseReason::kInvalidInput);
    EXPECT_FALSE(r.event.latched);
    EXPECT_FALSE(machine_->latched());
  }
}

TEST_F(ModeMachineTest, AClockThatGoesBackwardsOrIsNotFiniteIsAnError) {
  Build();
  const PolicyOutput out = Output(kModeDense, At(0, 0, 0));
  clock_.Set(2.0);
  Tick(out, At(0, 0, 0));
  TickResult r;
  clock_.Set(1.0);
  EXPECT_EQ(machine_->Tick(out, At(0, 0, 0), &r).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(r.command.source, CommandSource::kHold);
  clock_.Set(kNaN);
  EXPECT_FALSE(machine_->Tick(out, At(0, 0, 0), &r).ok());
  clock_.Set(2.0);  // the same reading again is fine
  EXPECT_TRUE(machine_->Tick(out, At(0, 0, 0), &r).ok());
}

TEST_F(ModeMachineTest, APolicyWithoutAModeHeadIsAlwaysDense) {
  Build();
  PolicyOutput out = Output(kModeSparse, At(1, 0, 0));
  out.has_mode = false;
  const TickResult r = Tick(out, At(0, 0, 0));
  EXPECT_EQ(r.event.mode, kModeDense);
  EXPECT_EQ(r.command.source, CommandSource::kDense);
}

TEST_F(ModeMachineTest, ResetForgetsTheLatchAndTheClockHistory) {
  Build();
  clock_.Set(7.0);
  EXPECT_TRUE(Tick(Output(kModeSparse, At(1, 0, 0)), At(0, 0, 0)).event.latched);
  machine_->Reset();
  EXPECT_FALSE(machine_->latched());
  clock_.Set(0.0);  // a new episode may restart the clock
  const TickResult r = Tick(Output(kModeDense, At(1, 0, 0)), At(0, 0, 0));
  EXPECT_EQ(r.command.source, CommandSource::kDense);
}

TEST_F(ModeMachineTest, CreateRejectsBadConfiguration) {
  std::unique_ptr<ModeMachine> m;
  EXPECT_FALSE(ModeMachine::Create({}, nullptr, nullptr, &m).ok());
  ModeMachineConfig config;
  for (double bad : {0.0, -1.0, kNaN}) {
    config.timeout_s = bad;
    EXPECT_EQ(ModeMachine::Create(config, &clock_, nullptr, &m).code(),
              StatusCode::kInvalidArgument);
  }
  config = {};
  config.controller.max_pos_step = 0.0;
  EXPECT_FALSE(ModeMachine::Create(config, &clock_, nullptr, &m).ok());
  config = {};
  config.mode_rule.kind = ModeRuleConfig::Kind::kHysteresis;
  config.mode_rule.exit_sparse = 0.7;  // above enter_sparse
  EXPECT_FALSE(ModeMachine::Create(config, &clock_, nullptr, &m).ok());
  EXPECT_EQ(m, nullptr);
}

TEST_F(ModeMachineTest, RotationWaypointsTurnTheArm) {
  Build();
  Pose robot = At(0, 0, 0);
  const PolicyOutput out = Output(kModeSparse, At(0, 0, 0, AboutZ(0.6)));
  int ticks = 0;
  for (; ticks < 10; ++ticks) {
    const TickResult r = Tick(out, robot);
    if (r.event.release == ReleaseReason::kReached) break;
    robot = Apply(robot, r.command);
  }
  EXPECT_EQ(ticks, 3);  // 0.25 + 0.25 + 0.1 rad
  EXPECT_NEAR(quat::AngleBetween(robot.quat_xyzw, AboutZ(0.6)), 0.0, 1e-6);
}

TEST(ModeMachineNames, EveryEnumValueHasItsLogName) {
  EXPECT_STREQ(CommandSourceName(CommandSource::kDense), "dense");
  EXPECT_STREQ(CommandSourceName(CommandSource::kWaypoint), "waypoint");
  EXPECT_STREQ(CommandSourceName(CommandSource::kHold), "hold");
  EXPECT_STREQ(ReleaseReasonName(ReleaseReason::kNone), "none");
  EXPECT_STREQ(ReleaseReasonName(ReleaseReason::kReached), "reached");
  EXPECT_STREQ(ReleaseReasonName(ReleaseReason::kTimeout), "timeout");
  EXPECT_STREQ(ReleaseReasonName(ReleaseReason::kUnsafe), "unsafe");
  EXPECT_STREQ(ReleaseReasonName(ReleaseReason::kInvalidInput), "invalid_input");
  EXPECT_STREQ(LatchRejectionName(LatchRejection::kNone), "none");
  EXPECT_STREQ(LatchRejectionName(LatchRejection::kNoWaypoint), "no_waypoint");
  EXPECT_STREQ(LatchRejectionName(LatchRejection::kInvalidWaypoint), "invalid_waypoint");
  EXPECT_STREQ(LatchRejectionName(LatchRejection::kCollision), "collision");
  EXPECT_STREQ(LatchRejectionName(LatchRejection::kStartsInContact), "starts_in_contact");
  EXPECT_STREQ(LatchRejectionName(LatchRejection::kOutsideWorkspace), "outside_workspace");
  EXPECT_STREQ(LatchRejectionName(LatchRejection::kCheckFailed), "check_failed");
}

}  // namespace
}  // namespace hydra
