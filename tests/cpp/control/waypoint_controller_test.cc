#include "hydra/waypoint_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "control/metric_action.h"
#include "control/quaternion.h"

namespace hydra {
namespace {

constexpr quat::Quat kIdentity = {0, 0, 0, 1};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

quat::Quat AboutAxis(double x, double y, double z, double angle) {
  const double n = std::sqrt(x * x + y * y + z * z);
  const double s = std::sin(angle / 2) / n;
  return {x * s, y * s, z * s, std::cos(angle / 2)};
}

ControllerStep StepOrDie(const WaypointController& c, const Pose& from, const Pose& to) {
  ControllerStep step;
  const Status s = c.Step(from, to, &step);
  EXPECT_TRUE(s.ok()) << s.message();
  return step;
}

TEST(WaypointController, CreateRejectsNonPositiveOrNonFiniteParameters) {
  WaypointController c;
  for (double bad : {0.0, -1.0, kNaN, kInf}) {
    WaypointControllerParams p;
    p.rot_tolerance = bad;
    const Status s = WaypointController::Create(p, &c);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("rot_tolerance"), std::string::npos) << s.message();
  }
  EXPECT_TRUE(WaypointController::Create(WaypointControllerParams::Sim(), &c).ok());
  EXPECT_TRUE(c.params().normalized_output);
}

TEST(WaypointController, ClipsThePositionStepToItsNorm) {
  const WaypointController c;
  const ControllerStep far = StepOrDie(c, {{0, 0, 0}, kIdentity}, {{0.3, 0.4, 0}, kIdentity});
  EXPECT_NEAR(far.action[0], 0.015, 1e-15);
  EXPECT_NEAR(far.action[1], 0.02, 1e-15);
  EXPECT_EQ(far.action[2], 0.0);
  EXPECT_FALSE(far.reached);
  EXPECT_NEAR(far.position_error, 0.5, 1e-15);
  const ControllerStep near = StepOrDie(c, {{1, 1, 1}, kIdentity}, {{1.01, 1, 1}, kIdentity});
  EXPECT_NEAR(near.action[0], 0.01, 1e-15);
}

TEST(WaypointController, CapsRotationAndEmitsWorldFrameRollPitchYaw) {
  const WaypointController c;
  const quat::Quat start = AboutAxis(1, 0, 0, 0.4);
  // Target: 1 rad about world z from the start (left-multiplied).
  const Pose target{{0, 0, 0}, quat::Multiply(AboutAxis(0, 0, 1, 1.0), start)};
  const ControllerStep step = StepOrDie(c, {{0, 0, 0}, start}, target);
  EXPECT_NEAR(step.action[3], 0.0, 1e-12);
  EXPECT_NEAR(step.action[4], 0.0, 1e-12);
  EXPECT_NEAR(step.action[5], 0.25, 1e-12);
  EXPECT_NEAR(step.angle_error, 1.0, 1e-12);
}

TEST(WaypointController, QuaternionSignDoesNotChangeTheAction) {
  const WaypointController c;
  const quat::Quat q = AboutAxis(0.2, 1, -0.5, 2.0);
  const Pose from{{0.1, 0.2, 0.3}, AboutAxis(1, 1, 1, 0.3)};
  const ControllerStep a = StepOrDie(c, from, {{0.2, 0.2, 0.3}, q});
  const ControllerStep b = StepOrDie(c, from, {{0.2, 0.2, 0.3}, {-q[0], -q[1], -q[2], -q[3]}});
  EXPECT_EQ(a.action, b.action);
  // A target equal to -current is no rotation at all.
  const quat::Quat f = from.quat_xyzw;
  const ControllerStep same = StepOrDie(c, from, {from.position, {-f[0], -f[1], -f[2], -f[3]}});
  for (double v : same.action) EXPECT_NEAR(v, 0.0, 1e-15);
  EXPECT_TRUE(same.reached);
}

TEST(WaypointController, HalfTurnStepsByTheCapAboutTheTurnAxis) {
  const WaypointController c;
  const ControllerStep step = StepOrDie(c, {{0, 0, 0}, kIdentity}, {{0, 0, 0}, {1, 0, 0, 0}});
  EXPECT_NEAR(std::fabs(step.action[3]), 0.25, 1e-12);
  EXPECT_NEAR(step.action[4], 0.0, 1e-12);
  EXPECT_NEAR(step.action[5], 0.0, 1e-12);
  EXPECT_NEAR(step.angle_error, M_PI, 1e-12);
}

TEST(WaypointController, ReachedNeedsBothErrorsStrictlyUnderTolerance) {
  const WaypointController c;
  EXPECT_TRUE(StepOrDie(c, {{0, 0, 0}, kIdentity}, {{0.0074, 0, 0}, kIdentity}).reached);
  EXPECT_FALSE(StepOrDie(c, {{0, 0, 0}, kIdentity}, {{0.0076, 0, 0}, kIdentity}).reached);
  EXPECT_TRUE(StepOrDie(c, {{0, 0, 0}, kIdentity}, {{0, 0, 0}, AboutAxis(0, 1, 0, 0.07)}).reached);
  EXPECT_FALSE(StepOrDie(c, {{0, 0, 0}, kIdentity}, {{0, 0, 0}, AboutAxis(0, 1, 0, 0.08)}).reached);
  EXPECT_FALSE(
      StepOrDie(c, {{0, 0, 0}, kIdentity}, {{0.0074, 0, 0}, AboutAxis(0, 1, 0, 0.08)}).reached);
}

TEST(WaypointController, SimPresetNormalizesToUnitRange) {
  WaypointController c;
  ASSERT_TRUE(WaypointController::Create(WaypointControllerParams::Sim(), &c).ok());
  const ControllerStep step =
      StepOrDie(c, {{0, 0, 0}, kIdentity}, {{0, 2, 0}, AboutAxis(0, 0, 1, -2.0)});
  EXPECT_NEAR(step.action[1], 1.0, 1e-12);
  EXPECT_NEAR(step.action[5], -1.0, 1e-12);
}

TEST(WaypointController, RejectsBadPosesWithoutTouchingTheOutput) {
  const WaypointController c;
  const Pose good{{0, 0, 0}, kIdentity};
  ControllerStep step;
  step.action[0] = 42.0;
  const Pose bad_pose[] = {{{kNaN, 0, 0}, kIdentity},
                           {{0, 0, kInf}, kIdentity},
                           {{0, 0, 0}, {0, 0, 0, 1.01}},
                           {{0, 0, 0}, {0, 0, 0, 0}},
                           {{0, 0, 0}, {kNaN, 0, 0, 1}}};
  for (const Pose& bad : bad_pose) {
    Status s = c.Step(bad, good, &step);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("current"), std::string::npos) << s.message();
    s = c.Step(good, bad, &step);
    EXPECT_NE(s.message().find("target"), std::string::npos) << s.message();
    PosePath path;
    EXPECT_FALSE(c.Path(good, bad, &path).ok());
  }
  EXPECT_EQ(step.action[0], 42.0);
  // Off unit by less than the tolerance: accepted and renormalized.
  EXPECT_TRUE(c.Step({{0, 0, 0}, {0, 0, 0, 1.0005}}, good, &step).ok());
  EXPECT_TRUE(step.reached);
}

TEST(WaypointController, PathCornersAreWhereTheFasterComponentFinishes) {
  const WaypointController c;  // 0.025 m, 0.25 rad per tick
  // 0.1 m needs 4 ticks, 0.6 rad needs 3: corners after ticks 2 and 3.
  const Pose from{{0, 0, 0}, kIdentity};
  const Pose to{{0.1, 0, 0}, AboutAxis(0, 0, 1, 0.6)};
  PosePath path;
  ASSERT_TRUE(c.Path(from, to, &path).ok());
  ASSERT_EQ(path.size, 4);
  EXPECT_NEAR(path.poses[1].position[0], 0.05, 1e-15);
  EXPECT_NEAR(quat::AngleBetween(path.poses[1].quat_xyzw, AboutAxis(0, 0, 1, 0.5)), 0, 1e-12);
  EXPECT_NEAR(path.poses[2].position[0], 0.075, 1e-15);
  EXPECT_NEAR(quat::AngleBetween(path.poses[2].quat_xyzw, to.quat_xyzw), 0, 1e-12);
  EXPECT_EQ(path.poses[3].position, to.position);

  ASSERT_TRUE(c.Path(from, {{1, 0, 0}, kIdentity}, &path).ok());  // translation only
  EXPECT_EQ(path.size, 2);
  ASSERT_TRUE(c.Path(from, from, &path).ok());  // no motion
  EXPECT_EQ(path.size, 2);
}

// Every pose the controller visits, when its commands are executed exactly,
// lies on Path(): on some piece at one common fraction for position and angle.
TEST(WaypointController, VisitedPosesLieOnThePath) {
  const WaypointController c;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose from{{u(rng), u(rng), u(rng)}, AboutAxis(u(rng), u(rng), u(rng), 3 * u(rng))};
    const Pose to{{from.position[0] + 0.3 * u(rng), from.position[1], from.position[2]},
                  AboutAxis(u(rng), u(rng), u(rng), 3 * u(rng))};
    PosePath path;
    ASSERT_TRUE(c.Path(from, to, &path).ok());
    Pose p = from;
    for (int tick = 0; tick < 60; ++tick) {
      bool on_path = false;
      for (int k = 0; k + 1 < path.size && !on_path; ++k) {
        const Pose& a = path.poses[k];
        const Pose& b = path.poses[k + 1];
        const double len = std::fabs(b.position[0] - a.position[0]);
        const double angle = quat::AngleBetween(a.quat_xyzw, b.quat_xyzw);
        const double t = len > 1e-12
                             ? (p.position[0] - a.position[0]) / (b.position[0] - a.position[0])
                             : quat::AngleBetween(a.quat_xyzw, p.quat_xyzw) / angle;
        if (!(t >= -1e-9 && t <= 1 + 1e-9)) continue;
        const quat::Quat q = quat::Slerp(a.quat_xyzw, b.quat_xyzw, t);
        on_path =
            std::fabs(a.position[0] + t * (b.position[0] - a.position[0]) - p.position[0]) < 1e-9 &&
            quat::AngleBetween(q, p.quat_xyzw) < 1e-7;
      }
      EXPECT_TRUE(on_path) << "trial " << trial << " tick " << tick;
      const ControllerStep step = StepOrDie(c, p, to);
      p = ApplyMetricAction(p, step.action.data());
    }
    EXPECT_NEAR(p.position[0], to.position[0], 1e-12);
    EXPECT_NEAR(quat::AngleBetween(p.quat_xyzw, to.quat_xyzw), 0.0, 1e-7);
  }
}

}  // namespace
}  // namespace hydra
