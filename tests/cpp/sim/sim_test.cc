// sim/: the MuJoCo tasks, their scenes and the scripted expert.
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "hydra/segment_checker.h"
#include "sim/expert.h"
#include "sim/task_env.h"

namespace hydra::sim {
namespace {

using Action = std::array<double, kActionDim>;

std::unique_ptr<TaskEnv> Make(const std::string& task) {
  std::unique_ptr<TaskEnv> env;
  Status s = TaskEnv::Create(task, &env);
  EXPECT_TRUE(s.ok()) << s.message();
  return env;
}

double Yaw(const Pose& p) {  // of the gripper's local x axis
  const auto& q = p.quat_xyzw;
  return std::atan2(2.0 * (q[0] * q[1] + q[3] * q[2]), 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]));
}

bool SameBits(const Observation& a, const Observation& b) {
  return std::memcmp(&a.ee, &b.ee, sizeof a.ee) == 0 &&
         std::memcmp(&a.gripper, &b.gripper, sizeof a.gripper) == 0 &&
         a.object.size() == b.object.size() &&
         std::memcmp(a.object.data(), b.object.data(), a.object.size() * sizeof(double)) == 0;
}

Pose At(double x, double y, double z, double yaw = 0.0) {  // gripper pointing down
  return {{x, y, z}, {std::cos(0.5 * yaw), std::sin(0.5 * yaw), 0.0, 0.0}};
}

TEST(SimTest, UnknownTaskIsNamed) {
  std::unique_ptr<TaskEnv> env;
  Status s = TaskEnv::Create("stack", &env);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("'stack'"), std::string::npos) << s.message();
}

TEST(SimTest, TasksHaveTheirNamesAndLayout) {
  for (const std::string& task : TaskNames()) {
    auto env = Make(task);
    EXPECT_EQ(env->name(), task);
    env->Reset(1);
    const Observation o = env->Observe();
    ASSERT_EQ(static_cast<int>(o.object.size()), env->ObjectDim());
    ASSERT_EQ(env->ObjectDim(), 17);
    for (int i = 0; i < 3; ++i) {  // object - ee and fixture - ee
      EXPECT_DOUBLE_EQ(o.object[11 + i], o.object[i] - o.ee.position[i]);
      EXPECT_DOUBLE_EQ(o.object[14 + i], o.object[7 + i] - o.ee.position[i]);
    }
    EXPECT_EQ(env->tick(), 0);
    EXPECT_FALSE(env->Success()) << task;
    EXPECT_GT(env->step_limit(), 0);
    EXPECT_TRUE(ValidateScene(env->scene()).ok());
  }
}

TEST(SimTest, SameSeedGivesTheBitwiseSameEpisode) {
  for (const std::string& task : TaskNames()) {
    auto env = Make(task);
    ExpertEpisode a, b;
    ASSERT_TRUE(RunExpert(env.get(), 7, &a).ok());
    ASSERT_TRUE(RunExpert(env.get(), 7, &b).ok());
    ASSERT_EQ(a.ticks.size(), b.ticks.size()) << task;
    for (size_t t = 0; t < a.ticks.size(); ++t) {
      ASSERT_TRUE(SameBits(a.ticks[t].observation, b.ticks[t].observation))
          << task << " tick " << t;
      ASSERT_EQ(std::memcmp(a.ticks[t].action.data(), b.ticks[t].action.data(), sizeof(Action)), 0);
    }
    ExpertEpisode c;
    ASSERT_TRUE(RunExpert(env.get(), 8, &c).ok());
    EXPECT_FALSE(SameBits(a.ticks[0].observation, c.ticks[0].observation)) << task;
  }
}

TEST(SimTest, StepRefusesNonFiniteActionsByDimAndLeavesTheState) {
  auto env = Make("transport");
  env->Reset(2);
  const Observation before = env->Observe();
  Action a{};
  a[4] = std::nan("");
  Status s = env->Step(a);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("action[4] (drot pitch)"), std::string::npos) << s.message();
  a[4] = 0.0;
  a[6] = INFINITY;
  s = env->Step(a);
  EXPECT_NE(s.message().find("action[6] (gripper) is inf"), std::string::npos) << s.message();
  EXPECT_EQ(env->tick(), 0);
  EXPECT_TRUE(SameBits(before, env->Observe()));
}

TEST(SimTest, GripperTracksCommandedDeltas) {
  auto env = Make("transport");
  env->Reset(3);
  const Observation start = env->Observe();
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(env->Step({0.02, 0, 0, 0, 0, 0, 0}).ok());
  Observation o = env->Observe();
  EXPECT_NEAR(o.ee.position[0] - start.ee.position[0], 0.2, 0.01);
  EXPECT_NEAR(o.ee.position[1], start.ee.position[1], 0.003);
  EXPECT_NEAR(o.ee.position[2], start.ee.position[2], 0.003);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(env->Step({0, 0, -0.01, 0, 0, 0.1, 0}).ok());
  o = env->Observe();
  EXPECT_NEAR(std::remainder(Yaw(o.ee) - Yaw(start.ee), 2 * M_PI), 0.5, 0.02);
  EXPECT_NEAR(o.ee.position[2] - start.ee.position[2], -0.05, 0.005);
  // Still pointing down: the local z axis is -z in the world.
  const auto& q = o.ee.quat_xyzw;
  EXPECT_NEAR(1.0 - 2.0 * (q[0] * q[0] + q[1] * q[1]), -1.0, 1e-3);
  EXPECT_LT(o.gripper, 0.02);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(env->Step({0, 0, 0, 0, 0, 0, 1}).ok());
  EXPECT_GT(env->Observe().gripper, 0.98);
}

// A plain scripted grasp (not the expert): above the block, down, close, up.
TEST(SimTest, AGraspLiftsTheBlockByFriction) {
  auto env = Make("transport");
  env->Reset(4);
  const auto toward = [&](double z, double grip, int ticks) {
    for (int i = 0; i < ticks; ++i) {
      const Observation o = env->Observe();
      Action a{};
      for (int k = 0; k < 2; ++k) a[k] = std::clamp(o.object[k] - o.ee.position[k], -0.02, 0.02);
      a[2] = std::clamp(z - o.ee.position[2], -0.02, 0.02);
      // Square to the block: its yaw modulo a quarter turn.
      const double block_yaw =
          std::atan2(2.0 * (o.object[3] * o.object[4] + o.object[6] * o.object[5]),
                     1.0 - 2.0 * (o.object[4] * o.object[4] + o.object[5] * o.object[5]));
      a[5] = std::clamp(0.5 * std::remainder(block_yaw - Yaw(o.ee), M_PI / 2), -0.2, 0.2);
      a[6] = grip;
      ASSERT_TRUE(env->Step(a).ok());
    }
  };
  toward(0.12, 0.0, 30);
  toward(0.025, 0.0, 15);
  toward(0.025, 1.0, 5);
  const double rest = env->Observe().object[2];
  toward(0.15, 1.0, 12);
  const Observation o = env->Observe();
  EXPECT_GT(o.object[2] - rest, 0.1);
  EXPECT_NEAR(o.object[2], o.ee.position[2], 0.01);
  EXPECT_GT(o.gripper, 0.4);  // closed on a 4.5 cm block: about half
  EXPECT_LT(o.gripper, 0.6);
  toward(0.15, 0.0, 15);  // let go: it falls
  EXPECT_LT(env->Observe().object[2], 0.05);
}

TEST(SimTest, ExpertSucceedsAndStartsUnsuccessful) {
  for (const std::string& task : TaskNames()) {
    auto env = Make(task);
    int wins = 0;
    for (uint64_t seed = 100; seed < 105; ++seed) {
      ExpertEpisode ep;
      ASSERT_TRUE(RunExpert(env.get(), seed, &ep).ok());
      EXPECT_FALSE(ep.ticks.front().success);
      wins += ep.success ? 1 : 0;
      EXPECT_GT(ep.dense_ticks, 10);
      EXPECT_LT(ep.dense_ticks, static_cast<int>(ep.ticks.size()) - 30);
      EXPECT_LE(static_cast<int>(ep.ticks.size()), env->step_limit());
    }
    EXPECT_GE(wins, 4) << task;
  }
}

TEST(SimTest, DenseTicksFollowTheClickRule) {
  EXPECT_EQ(DenseTicks({false, true, false, true, true, false, true}),
            (std::vector<bool>{false, false, false, true, true, false, false}));
}

TEST(SimTest, ExpertClicksOnceAtTheCarryWaypoint) {
  auto env = Make("transport");
  ExpertEpisode ep;
  ASSERT_TRUE(RunExpert(env.get(), 5, &ep).ok());
  std::vector<bool> clicks;
  for (const auto& t : ep.ticks) clicks.push_back(t.click);
  const std::vector<bool> dense = DenseTicks(clicks);
  int isolated = 0, dense_periods = 0;
  for (size_t t = 0; t < clicks.size(); ++t) {
    isolated += clicks[t] && !dense[t];
    dense_periods += dense[t] && (t == 0 || !dense[t - 1]);
  }
  EXPECT_EQ(isolated, 1);
  EXPECT_EQ(dense_periods, 2);  // grasp and lift; place, release and retreat
}

std::unique_ptr<SegmentChecker> Checker(const Scene& scene, double margin = 0.0) {
  std::unique_ptr<SegmentChecker> c;
  Status s = SegmentChecker::Create(scene, SegmentCheckerOptions{margin}, &c);
  EXPECT_TRUE(s.ok()) << s.message();
  return c;
}

TEST(SimTest, TransportSceneRejectsAPathThroughTheBinWall) {
  auto env = Make("transport");
  env->Reset(6);
  const Observation o = env->Observe();
  const double bx = o.object[7], by = o.object[8];
  auto checker = Checker(env->scene(), 0.002);
  SegmentCheck check;
  // From inside the bin at placing height, out sideways through a wall.
  ASSERT_TRUE(checker->CheckSegment(At(bx, by, 0.05), At(bx, by + 0.25, 0.05), &check).ok());
  EXPECT_EQ(check.verdict, SegmentVerdict::kCollision);
  EXPECT_EQ(check.obstacle.rfind("bin_wall", 0), 0u) << check.obstacle;
  // Up out of it and across, clear of the walls.
  ASSERT_TRUE(checker->CheckSegment(At(bx, by, 0.05), At(bx, by, 0.2), &check).ok());
  EXPECT_TRUE(check.safe()) << SegmentVerdictName(check.verdict) << " " << check.obstacle;
  ASSERT_TRUE(
      checker->CheckSegment(At(bx, by, 0.2), At(o.object[0], o.object[1], 0.2), &check).ok());
  EXPECT_TRUE(check.safe()) << SegmentVerdictName(check.verdict) << " " << check.obstacle;
  // The grasp pose at the block does not start in contact with the table.
  ASSERT_TRUE(checker
                  ->CheckSegment(At(o.object[0], o.object[1], 0.025),
                                 At(o.object[0], o.object[1], 0.12), &check)
                  .ok());
  EXPECT_TRUE(check.safe()) << SegmentVerdictName(check.verdict) << " " << check.obstacle;
}

TEST(SimTest, InsertSceneRejectsAPathThroughThePost) {
  auto env = Make("insert");
  env->Reset(6);
  const Observation o = env->Observe();
  const double px = o.object[7], py = o.object[8];
  auto checker = Checker(env->scene(), 0.002);
  SegmentCheck check;
  // Along x at yaw 0 the open fingers straddle the post (and the palm clears
  // its top); along y a finger runs into it.
  ASSERT_TRUE(checker->CheckSegment(At(px - 0.2, py, 0.04), At(px + 0.2, py, 0.04), &check).ok());
  EXPECT_TRUE(check.safe()) << SegmentVerdictName(check.verdict) << " " << check.obstacle;
  ASSERT_TRUE(checker->CheckSegment(At(px, py - 0.2, 0.04), At(px, py + 0.2, 0.04), &check).ok());
  EXPECT_EQ(check.verdict, SegmentVerdict::kCollision);
  EXPECT_EQ(check.obstacle, "post");
  ASSERT_TRUE(checker->CheckSegment(At(px - 0.2, py, 0.2), At(px + 0.2, py, 0.2), &check).ok());
  EXPECT_TRUE(check.safe()) << SegmentVerdictName(check.verdict) << " " << check.obstacle;
  // The expert's grasp height on the handle: clear of the table.
  ASSERT_TRUE(checker
                  ->CheckSegment(At(o.object[0], o.object[1], 0.012),
                                 At(o.object[0], o.object[1], 0.12), &check)
                  .ok());
  EXPECT_TRUE(check.safe()) << SegmentVerdictName(check.verdict) << " " << check.obstacle;
  // Leaving the workspace is refused too.
  ASSERT_TRUE(checker->CheckSegment(At(0.5, 0, 0.2), At(0.5, 0, 0.8), &check).ok());
  EXPECT_EQ(check.verdict, SegmentVerdict::kOutsideWorkspace);
}

TEST(SimTest, PerturbationsChangeTheEpisode) {
  auto env = Make("transport");
  const auto run = [&](const Perturbation& p) {
    env->Reset(9, p);
    for (int i = 0; i < 5; ++i) EXPECT_TRUE(env->Step({0.01, 0, 0, 0, 0, 0, 0}).ok());
    return env->Observe();
  };
  const Observation plain = run({});
  EXPECT_TRUE(SameBits(plain, run({})));
  Perturbation noise;
  noise.action_noise_std = 0.005;
  const Observation noisy = run(noise);
  EXPECT_GT(std::abs(noisy.ee.position[1] - plain.ee.position[1]), 1e-4);
  EXPECT_TRUE(SameBits(noisy, run(noise)));  // seeded
  Perturbation push;
  push.push_tick = 2;
  push.push_velocity = {0.0, 0.5, 0.0};
  const Observation pushed = run(push);
  EXPECT_GT(std::abs(pushed.object[1] - plain.object[1]), 0.01);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(pushed.ee.position[i], plain.ee.position[i], 1e-4);
}

TEST(SimTest, AnUnstableStepIsNamedUntilTheNextReset) {
  auto env = Make("transport");
  env->Reset(9);
  EXPECT_TRUE(env->Step({0.01, 0, 0, 0, 0, 0, 0}).ok());
  EXPECT_EQ(env->instability(), "");
  Perturbation blast;  // a velocity past mjMAXVAL: MuJoCo resets its state
  blast.push_tick = 1;
  blast.push_velocity = {1e12, 0.0, 0.0};
  env->Reset(9, blast);
  EXPECT_TRUE(env->Step({0, 0, 0, 0, 0, 0, 0}).ok());
  EXPECT_EQ(env->instability(), "");
  EXPECT_TRUE(env->Step({0, 0, 0, 0, 0, 0, 0}).ok());
  EXPECT_NE(env->instability().find("MuJoCo mjWARN_BADQ"), std::string::npos) << env->instability();
  EXPECT_NE(env->instability().find("on tick 1"), std::string::npos) << env->instability();
  env->Reset(9);  // the next episode starts sound
  EXPECT_TRUE(env->Step({0.01, 0, 0, 0, 0, 0, 0}).ok());
  EXPECT_EQ(env->instability(), "");
}

}  // namespace
}  // namespace hydra::sim
