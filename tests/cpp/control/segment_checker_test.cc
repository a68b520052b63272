#include "hydra/segment_checker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "control/quaternion.h"
#include "scene_builders.h"

namespace hydra {
namespace {

using testing::AboutZ;
using testing::At;
using testing::Box;
using testing::CubeGripperScene;
using testing::Round;

std::unique_ptr<SegmentChecker> MakeChecker(const Scene& scene, double margin = 0.0) {
  std::unique_ptr<SegmentChecker> checker;
  const Status s = SegmentChecker::Create(scene, SegmentCheckerOptions{margin}, &checker);
  EXPECT_TRUE(s.ok()) << s.message();
  return checker;
}

SegmentCheck Check(const SegmentChecker& checker, const Pose& from, const Pose& to) {
  SegmentCheck check;
  const Status s = checker.CheckSegment(from, to, &check);
  EXPECT_TRUE(s.ok()) << s.message();
  return check;
}

Pose Lerp(const Pose& a, const Pose& b, double t) {
  Pose p;
  for (int i = 0; i < 3; ++i) p.position[i] = a.position[i] + t * (b.position[i] - a.position[i]);
  p.quat_xyzw = quat::Slerp(a.quat_xyzw, b.quat_xyzw, t);
  return p;
}

// First of n + 1 evenly spaced poses along from -> to where the gripper touches
// something (a static check), as a fraction; 2 when none does.
double FirstSampledContact(const SegmentChecker& checker, const Pose& from, const Pose& to, int n) {
  for (int i = 0; i <= n; ++i) {
    const Pose p = Lerp(from, to, static_cast<double>(i) / n);
    if (!Check(checker, p, p).safe()) return static_cast<double>(i) / n;
  }
  return 2.0;
}

TEST(SegmentChecker, DetectsA1cmWallAcrossA1mSegmentThatTenSamplesMiss) {
  Scene scene = CubeGripperScene();  // 2 cm cube
  scene.obstacles.push_back(Box("wall", 0.01, 1.0, 1.0, At(0.5, 0, 0)));
  const auto checker = MakeChecker(scene);
  const Pose from = At(0, 0, 0), to = At(1, 0, 0);
  // FCL's default request checks 10 evenly spaced poses; none of them touches.
  EXPECT_EQ(FirstSampledContact(*checker, from, to, 9), 2.0);
  const SegmentCheck check = Check(*checker, from, to);
  EXPECT_EQ(check.verdict, SegmentVerdict::kCollision);
  EXPECT_EQ(check.obstacle, "wall");
  EXPECT_EQ(check.piece, 0);
  EXPECT_NEAR(check.time_of_contact, 0.485, 1e-3);  // front face 0.495 reaches the wall
  EXPECT_LE(check.time_of_contact, 0.485 + 1e-9);   // never late
}

TEST(SegmentChecker, DetectsARotationOnlySwingIntoAPost) {
  // A 20 cm finger sticking out along the end-effector's x axis, swung about z
  // from -60 to +60 degrees; the post sits at 0 degrees, 15 cm out.
  Scene scene;
  scene.gripper.push_back(Box("finger", 0.2, 0.02, 0.02, At(0.1, 0, 0)));
  scene.obstacles.push_back(Box("post", 0.02, 0.02, 0.5, At(0.15, 0, 0)));
  const auto checker = MakeChecker(scene);
  const Pose from = At(0.0, 0, 0, AboutZ(-M_PI / 3)), to = At(0.0, 0, 0, AboutZ(M_PI / 3));
  EXPECT_TRUE(Check(*checker, from, from).safe());
  EXPECT_TRUE(Check(*checker, to, to).safe());
  const double sampled = FirstSampledContact(*checker, from, to, 20000);
  ASSERT_LT(sampled, 1.0);
  const SegmentCheck check = Check(*checker, from, to);
  EXPECT_EQ(check.verdict, SegmentVerdict::kCollision);
  EXPECT_EQ(check.obstacle, "post");
  EXPECT_NEAR(check.time_of_contact, sampled, 1e-3);
  EXPECT_LE(check.time_of_contact, sampled + 1e-9);
}

TEST(SegmentChecker, EndingOneMillimetreShortIsRejectedWithA5mmMarginOnly) {
  Scene scene = CubeGripperScene();
  scene.obstacles.push_back(Box("block", 0.1, 0.1, 0.1, At(0.55, 0, 0)));  // face at x = 0.5
  const Pose from = At(0, 0, 0), to = At(0.489, 0, 0);  // cube front ends at 0.499
  const SegmentCheck exact = Check(*MakeChecker(scene, 0.0), from, to);
  EXPECT_EQ(exact.verdict, SegmentVerdict::kFree);
  EXPECT_EQ(exact.time_of_contact, 1.0);
  EXPECT_TRUE(exact.obstacle.empty());
  const SegmentCheck padded = Check(*MakeChecker(scene, 0.005), from, to);
  EXPECT_EQ(padded.verdict, SegmentVerdict::kCollision);
  EXPECT_EQ(padded.obstacle, "block");
  EXPECT_NEAR(padded.time_of_contact, 0.485 / 0.489, 1e-3);  // inflated front 0.015 ahead
}

TEST(SegmentChecker, ResultOutlivesTheChecker) {
  Scene scene = CubeGripperScene();
  scene.obstacles.push_back(Box("a block with a name too long for the small-string buffer", 0.1,
                                0.1, 0.1, At(0.55, 0, 0)));
  SegmentCheck kept;
  {
    const auto checker = MakeChecker(scene);
    kept = Check(*checker, At(0, 0, 0), At(1, 0, 0));
  }
  scene.obstacles.clear();
  EXPECT_EQ(kept.verdict, SegmentVerdict::kCollision);
  EXPECT_EQ(kept.obstacle, "a block with a name too long for the small-string buffer");
}

TEST(SegmentChecker, StartInContactIsReportedEvenWhenMovingAway) {
  Scene scene = CubeGripperScene();
  scene.obstacles.push_back(Box("block", 0.1, 0.1, 0.1, At(0.55, 0, 0)));
  const auto checker = MakeChecker(scene);
  const SegmentCheck overlapping = Check(*checker, At(0.495, 0, 0), At(0, 0, 0));
  EXPECT_EQ(overlapping.verdict, SegmentVerdict::kStartsInContact);
  EXPECT_EQ(overlapping.time_of_contact, 0.0);
  EXPECT_EQ(overlapping.obstacle, "block");
  // 3 mm clear, but within a 5 mm margin: in contact for the inflated gripper.
  const SegmentCheck near = Check(*MakeChecker(scene, 0.005), At(0.487, 0, 0), At(0, 0, 0));
  EXPECT_EQ(near.verdict, SegmentVerdict::kStartsInContact);
  EXPECT_TRUE(Check(*checker, At(0.487, 0, 0), At(0, 0, 0)).safe());
}

TEST(SegmentChecker, WorkspaceBoundsTheControlledPoint) {
  Scene scene = CubeGripperScene();
  scene.workspace = Workspace{{-1, -1, -1}, {0.5, 1, 1}};
  const auto checker = MakeChecker(scene);
  const SegmentCheck exits = Check(*checker, At(0, 0, 0), At(1, 0, 0));
  EXPECT_EQ(exits.verdict, SegmentVerdict::kOutsideWorkspace);
  EXPECT_DOUBLE_EQ(exits.time_of_contact, 0.5);
  EXPECT_TRUE(exits.obstacle.empty());
  EXPECT_EQ(Check(*checker, At(0.6, 0, 0), At(0, 0, 0)).time_of_contact, 0.0);
  EXPECT_EQ(Check(*checker, At(0.6, 0, 0), At(0, 0, 0)).verdict, SegmentVerdict::kOutsideWorkspace);
  // The box bounds the point, not the gripper: ending on the boundary is inside.
  EXPECT_TRUE(Check(*checker, At(0, 0, 0), At(0.5, 0, 0)).safe());
}

TEST(SegmentChecker, ReportsTheEarlierOfContactAndWorkspaceExit) {
  Scene scene = CubeGripperScene();
  scene.workspace = Workspace{{-1, -1, -1}, {0.8, 1, 1}};
  scene.obstacles.push_back(Box("wall", 0.01, 1.0, 1.0, At(0.5, 0, 0)));
  const auto checker = MakeChecker(scene);
  EXPECT_EQ(Check(*checker, At(0, 0, 0), At(1, 0, 0)).verdict, SegmentVerdict::kCollision);
  EXPECT_EQ(Check(*checker, At(1.0, 0.5, 0), At(0.7, 0.5, 0)).verdict,
            SegmentVerdict::kOutsideWorkspace);
}

TEST(SegmentChecker, PathReportsTheViolatingPiece) {
  Scene scene = CubeGripperScene();
  scene.obstacles.push_back(Box("wall", 0.01, 1.0, 1.0, At(0.5, 0, 0)));
  const auto checker = MakeChecker(scene);
  PosePath path;
  path.size = 3;
  path.poses[0] = At(0, 0.8, 0);  // beyond the wall's end (y <= 0.5)
  path.poses[1] = At(0.3, 0.8, 0);
  path.poses[2] = At(0.8, 0.0, 0);  // crosses x = 0.5 at y = 0.48
  EXPECT_TRUE(Check(*checker, path.poses[0], path.poses[1]).safe());
  SegmentCheck check;
  ASSERT_TRUE(checker->CheckPath(path, &check).ok());
  EXPECT_EQ(check.verdict, SegmentVerdict::kCollision);
  EXPECT_EQ(check.piece, 1);
}

// Conservative advancement agrees with dense static sampling for every shape
// pair, on a segment that translates and rotates past an offset obstacle.
TEST(SegmentChecker, EveryShapePairMatchesDenseSampling) {
  const ShapeType kRound[] = {ShapeType::kSphere, ShapeType::kCapsule, ShapeType::kCylinder};
  std::vector<ScenePart> grippers = {Box("g", 0.03, 0.08, 0.02, At(0, 0.02, 0))};
  for (ShapeType t : kRound) grippers.push_back(Round("g", t, 0.015, 0.06, At(0, 0.02, 0)));
  std::vector<ScenePart> obstacles = {Box("o", 0.05, 0.1, 0.08, At(0.5, 0.04, 0.01))};
  for (ShapeType t : kRound) obstacles.push_back(Round("o", t, 0.04, 0.1, At(0.5, 0.04, 0.01)));
  ScenePart convex;
  convex.name = "o";
  convex.shape.type = ShapeType::kConvex;
  convex.shape.points = {{0, 0, 0}, {0.08, 0, 0}, {0, 0.08, 0}, {0, 0, 0.08}, {0.05, 0.05, 0.05}};
  convex.pose = At(0.47, 0.0, -0.03, AboutZ(0.3));
  obstacles.push_back(convex);
  const Pose from = At(0, 0, 0, AboutZ(-0.5)), to = At(1, 0.05, 0.02, AboutZ(1.5));
  for (const ScenePart& g : grippers) {
    for (const ScenePart& o : obstacles) {
      Scene scene;
      scene.gripper = {g};
      scene.obstacles = {o};
      const auto checker = MakeChecker(scene);
      const double sampled = FirstSampledContact(*checker, from, to, 2000);
      const SegmentCheck check = Check(*checker, from, to);
      const std::string pair =
          std::string(ShapeTypeName(g.shape.type)) + " vs " + ShapeTypeName(o.shape.type);
      ASSERT_LT(sampled, 1.0) << pair;
      EXPECT_EQ(check.verdict, SegmentVerdict::kCollision) << pair;
      EXPECT_LE(check.time_of_contact, sampled + 1e-9) << pair;
      EXPECT_GE(check.time_of_contact, sampled - 3e-3) << pair;
    }
  }
}

// A palm and two fingers, offset from the controlled point.
Scene HandScene() {
  Scene s;
  s.gripper = {Box("palm", 0.06, 0.2, 0.06, At(0, 0, 0.05)),
               Box("finger_l", 0.02, 0.02, 0.05, At(0, 0.04, 0)),
               Box("finger_r", 0.02, 0.02, 0.05, At(0, -0.04, 0))};
  return s;
}

// The per-part broadphase prunes nothing it should keep: the 50-box answer
// equals the earliest answer over 50 single-box checkers.
TEST(SegmentChecker, BroadphaseAgreesWithCheckingEveryObstacle) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Scene scene = HandScene();
  for (int i = 0; i < 50; ++i) {
    scene.obstacles.push_back(Box("box" + std::to_string(i), 0.05 + 0.1 * std::fabs(u(rng)), 0.05,
                                  0.1, At(u(rng), u(rng), 0.2 * u(rng), AboutZ(3 * u(rng)))));
  }
  const auto all = MakeChecker(scene);
  std::vector<std::unique_ptr<SegmentChecker>> singles;
  for (const ScenePart& box : scene.obstacles) {
    Scene one = HandScene();
    one.obstacles = {box};
    singles.push_back(MakeChecker(one));
  }
  int hits = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Pose from = At(u(rng), u(rng), 0.2 * u(rng), AboutZ(3 * u(rng)));
    const Pose to = At(from.position[0] + 0.4 * u(rng), from.position[1] + 0.4 * u(rng),
                       from.position[2], AboutZ(3 * u(rng)));
    SegmentCheck best;
    for (const auto& single : singles) {
      const SegmentCheck c = Check(*single, from, to);
      if (!c.safe() && (best.safe() || c.time_of_contact < best.time_of_contact)) best = c;
    }
    const SegmentCheck c = Check(*all, from, to);
    EXPECT_EQ(c.verdict, best.verdict) << trial;
    EXPECT_EQ(c.time_of_contact, best.time_of_contact) << trial;
    EXPECT_EQ(c.obstacle, best.obstacle) << trial;
    hits += c.safe() ? 0 : 1;
  }
  EXPECT_GT(hits, 20);  // the trials exercise both outcomes
  EXPECT_LT(hits, 180);
}

TEST(SegmentChecker, StopBeforeBacksOffByTheMarginAndTheStopIsSafe) {
  Scene scene = CubeGripperScene();
  scene.obstacles.push_back(Box("wall", 0.01, 1.0, 1.0, At(0.5, 0, 0)));
  const auto checker = MakeChecker(scene, 0.005);
  PosePath path;
  path.size = 2;
  path.poses[0] = At(0, 0, 0);
  path.poses[1] = At(1, 0, 0);
  SegmentCheck check;
  ASSERT_TRUE(checker->CheckPath(path, &check).ok());
  ASSERT_EQ(check.verdict, SegmentVerdict::kCollision);
  EXPECT_NEAR(check.time_of_contact, 0.48, 1e-3);
  Pose stop;
  ASSERT_TRUE(checker->StopBefore(path, check, &stop));
  EXPECT_NEAR(stop.position[0], check.time_of_contact - 0.005, 1e-12);
  EXPECT_TRUE(Check(*checker, path.poses[0], stop).safe());
  // Nothing to keep: a violation within the margin of the start, or start contact.
  path.poses[0] = At(0.478, 0, 0);
  ASSERT_TRUE(checker->CheckPath(path, &check).ok());
  ASSERT_EQ(check.verdict, SegmentVerdict::kCollision);
  EXPECT_FALSE(checker->StopBefore(path, check, &stop));
  path.poses[0] = At(0.49, 0, 0);
  ASSERT_TRUE(checker->CheckPath(path, &check).ok());
  ASSERT_EQ(check.verdict, SegmentVerdict::kStartsInContact);
  EXPECT_FALSE(checker->StopBefore(path, check, &stop));
}

TEST(SegmentChecker, RejectsBadPosesPathsAndOptions) {
  Scene scene = CubeGripperScene();
  const auto checker = MakeChecker(scene);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SegmentCheck check;
  EXPECT_EQ(checker->CheckSegment(At(nan, 0, 0), At(0, 0, 0), &check).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(checker->CheckSegment(At(0, 0, 0), {{0, 0, 0}, {0, 0, 0.5, 0.5}}, &check).code(),
            StatusCode::kInvalidArgument);
  PosePath one;
  one.size = 1;
  EXPECT_EQ(checker->CheckPath(one, &check).code(), StatusCode::kInvalidArgument);
  std::unique_ptr<SegmentChecker> out;
  EXPECT_EQ(SegmentChecker::Create(scene, SegmentCheckerOptions{-0.001}, &out).code(),
            StatusCode::kInvalidArgument);
  EXPECT_FALSE(SegmentChecker::Create(scene, SegmentCheckerOptions{nan}, &out).ok());
  scene.obstacles.push_back(Box("a", 1, 1, 1, At(5, 0, 0)));
  scene.obstacles.push_back(Box("a", 1, 1, 1, At(-5, 0, 0)));
  const Status dup = SegmentChecker::Create(scene, SegmentCheckerOptions{}, &out);
  EXPECT_NE(dup.message().find("duplicate name"), std::string::npos) << dup.message();
  EXPECT_EQ(out, nullptr);
}

TEST(SegmentChecker, EmptySceneAndNoMotionAreFree) {
  const auto checker = MakeChecker(CubeGripperScene());
  EXPECT_TRUE(Check(*checker, At(0, 0, 0), At(1, 2, 3, AboutZ(2))).safe());
  EXPECT_TRUE(Check(*checker, At(0, 0, 0), At(0, 0, 0)).safe());
}

}  // namespace
}  // namespace hydra
