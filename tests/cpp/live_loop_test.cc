// LiveLoop: every hold reason from its own cause, with an injected clock;
// committed ticks equal a Policy + ModeMachine stepped by hand, bit for bit;
// a dropped tick leaves the LSTM and mode machine state as they were.
#include "hydra/live_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "blob_bytes.h"
#include "fixture_path.h"
#include "util/alloc_counter.h"

namespace hydra {
namespace {

// Reads return `now`, then add `per_read` (a step that "takes" time).
class ScriptClock : public ControlClock {
 public:
  double Now() override {
    const double t = now;
    now += per_read;
    return t;
  }
  double now = 100.0;
  double per_read = 0.0;
};

// small_two_camera: cameras image, ego_image (48x64), ee_position, ee_orientation, gripper_pos.
struct Inputs {
  std::vector<uint8_t> image, ego;
  std::array<float, 3> position{0.1f, -0.2f, 0.3f};
  std::array<float, 4> quat{0.f, 0.f, 0.f, 1.f};
  float gripper = 0.02f;

  explicit Inputs(int seed) : image(48 * 64 * 3), ego(48 * 64 * 3) {
    uint32_t x = 2654435761u * static_cast<uint32_t>(seed + 1);
    for (auto* frame : {&image, &ego})
      for (uint8_t& v : *frame) v = static_cast<uint8_t>((x = x * 1664525u + 1013904223u) >> 24);
    position[0] += 0.01f * seed;
  }
  ImageView View(const std::vector<uint8_t>& f) const { return {f.data(), 48, 64, 3, 0}; }
};

std::unique_ptr<Policy> LoadPolicy() {
  std::unique_ptr<Policy> p;
  const Status s = Policy::Load(testing::Fixture("small_two_camera.hblob"), {}, &p);
  EXPECT_TRUE(s.ok()) << s.message();
  return p;
}

class LiveLoopTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(Make(LiveLoopOptions{})); }

  bool Make(LiveLoopOptions options) {
    options.clock = &clock_;
    const Status s = LiveLoop::Create(LoadPolicy(), nullptr, options, &loop_);
    EXPECT_TRUE(s.ok()) << s.message();
    return s.ok();
  }

  // Every input, stamped `stamp` (default: the clock's now).
  void SetAll(const Inputs& in, double stamp = -1.0) {
    if (stamp < 0) stamp = clock_.now;
    ASSERT_TRUE(loop_->SetImage("image", in.View(in.image), stamp).ok());
    ASSERT_TRUE(loop_->SetImage("ego_image", in.View(in.ego), stamp).ok());
    ASSERT_TRUE(loop_->SetLowDim("ee_position", in.position.data(), 3, stamp).ok());
    ASSERT_TRUE(loop_->SetLowDim("ee_orientation", in.quat.data(), 4, stamp).ok());
    ASSERT_TRUE(loop_->SetLowDim("gripper_pos", &in.gripper, 1, stamp).ok());
  }

  LiveTick Tick() {
    LiveTick t;
    loop_->Tick(&t);
    clock_.now += 0.1;
    return t;
  }

  ScriptClock clock_;
  std::unique_ptr<LiveLoop> loop_;
};

// The same ticks by hand: Policy::Step then ModeMachine::Tick on a control
// clock advanced 0.1 s per tick.
class ByHand {
 public:
  ByHand() : policy_(LoadPolicy()) {
    EXPECT_TRUE(ModeMachine::Create({}, &clock_, nullptr, &machine_).ok());
  }
  TickResult Tick(const Inputs& in, PolicyOutput* out) {
    InputMap map;
    map.SetImage("image", in.View(in.image));
    map.SetImage("ego_image", in.View(in.ego));
    map.SetLowDim("ee_position", in.position.data(), 3);
    map.SetLowDim("ee_orientation", in.quat.data(), 4);
    map.SetLowDim("gripper_pos", &in.gripper, 1);
    EXPECT_TRUE(policy_->Step(map, out).ok());
    Pose eef;
    for (int i = 0; i < 3; ++i) eef.position[i] = in.position[i];
    for (int i = 0; i < 4; ++i) eef.quat_xyzw[i] = in.quat[i];
    TickResult r;
    EXPECT_TRUE(machine_->Tick(*out, eef, &r).ok());
    clock_.Advance(0.1);
    return r;
  }

 private:
  std::unique_ptr<Policy> policy_;
  ManualClock clock_;
  std::unique_ptr<ModeMachine> machine_;
};

void ExpectSameCommand(const Command& a, const Command& b, int tick) {
  EXPECT_EQ(a.source, b.source) << "tick " << tick;
  ASSERT_EQ(a.action_dim, b.action_dim) << "tick " << tick;
  for (int i = 0; i < a.action_dim; ++i) EXPECT_EQ(a.action[i], b.action[i]) << "tick " << tick;
}

TEST_F(LiveLoopTest, FreshInputsGiveTheModeMachinesCommandsBitwise) {
  ByHand by_hand;
  for (int t = 0; t < 12; ++t) {  // past reset_every = 10
    const Inputs in(t);
    SetAll(in);
    const LiveTick live = Tick();
    ASSERT_EQ(live.hold, HoldReason::kNone) << live.detail;
    EXPECT_EQ(live.tick, t);
    EXPECT_TRUE(live.detail.empty());
    PolicyOutput out;
    const TickResult r = by_hand.Tick(in, &out);
    ExpectSameCommand(live.result.command, r.command, t);
    EXPECT_EQ(live.result.event.mode, r.event.mode);
    for (int i = 0; i < 7; ++i) EXPECT_EQ(live.output.action[i], out.action[i]);
  }
  EXPECT_EQ(loop_->counters().ticks, 12);
  EXPECT_EQ(loop_->counters().count(HoldReason::kNone), 12);
}

TEST_F(LiveLoopTest, NothingReceivedIsStale) {
  const LiveTick t = Tick();
  EXPECT_EQ(t.hold, HoldReason::kStale);
  EXPECT_EQ(t.detail, "input 'image': nothing received yet");
  EXPECT_EQ(t.result.command.source, CommandSource::kHold);
}

TEST_F(LiveLoopTest, AnOldInputIsStaleAndNamed) {
  const Inputs in(0);
  SetAll(in);
  ASSERT_TRUE(loop_->SetImage("ego_image", in.View(in.ego), clock_.now - 0.2).ok());
  const LiveTick t = Tick();
  EXPECT_EQ(t.hold, HoldReason::kStale);
  EXPECT_NE(t.detail.find("input 'ego_image' is 0.2"), std::string::npos) << t.detail;
  EXPECT_NE(t.detail.find("max_age_s 0.15"), std::string::npos) << t.detail;
  EXPECT_EQ(loop_->counters().count(HoldReason::kStale), 1);
  EXPECT_EQ(loop_->policy().tick(), 0);
}

TEST_F(LiveLoopTest, InputsTooFarApartAreSkewed) {
  LiveLoopOptions options;
  options.max_age_s = 1.0;
  options.max_skew_s = 0.05;
  ASSERT_TRUE(Make(options));
  const Inputs in(0);
  SetAll(in, clock_.now - 0.02);
  ASSERT_TRUE(loop_->SetLowDim("gripper_pos", &in.gripper, 1, clock_.now - 0.09).ok());
  const LiveTick t = Tick();
  EXPECT_EQ(t.hold, HoldReason::kSkewed);
  EXPECT_NE(t.detail.find("inputs 'gripper_pos' and 'image' are 0.07"), std::string::npos)
      << t.detail;
  EXPECT_EQ(loop_->counters().count(HoldReason::kSkewed), 1);
}

TEST_F(LiveLoopTest, AStampAheadOfTheClockIsInvalid) {
  SetAll(Inputs(0), clock_.now + 0.5);
  const LiveTick t = Tick();
  EXPECT_EQ(t.hold, HoldReason::kInvalidInput);
  EXPECT_NE(t.detail.find("ahead of the clock"), std::string::npos) << t.detail;
}

// A tick over its deadline is undone: the next tick steps from the state
// before it, exactly as if it had never run.
TEST_F(LiveLoopTest, AMissedDeadlineLeavesTheStateAsItWas) {
  ByHand by_hand;
  PolicyOutput out;
  const Inputs first(0), dropped(1), second(2);
  SetAll(first);
  ASSERT_EQ(Tick().hold, HoldReason::kNone);
  by_hand.Tick(first, &out);

  SetAll(dropped);
  clock_.per_read = 0.09;  // start read t, end read t + 0.09 > deadline_s 0.08
  const LiveTick missed = Tick();
  clock_.per_read = 0.0;
  EXPECT_EQ(missed.hold, HoldReason::kDeadlineMissed);
  EXPECT_NEAR(missed.elapsed_s, 0.09, 1e-9);
  EXPECT_NE(missed.detail.find("deadline_s 0.08"), std::string::npos) << missed.detail;
  EXPECT_EQ(loop_->policy().tick(), 1);
  EXPECT_EQ(missed.tick, -1);

  SetAll(second);
  const LiveTick next = Tick();
  ASSERT_EQ(next.hold, HoldReason::kNone) << next.detail;
  EXPECT_EQ(next.tick, 1);
  const TickResult r = by_hand.Tick(second, &out);
  ExpectSameCommand(next.result.command, r.command, 1);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(next.output.action[i], out.action[i]);
  EXPECT_EQ(loop_->counters().count(HoldReason::kDeadlineMissed), 1);
}

// A hold is a zero delta that keeps the last command's gripper.
TEST_F(LiveLoopTest, AHoldKeepsTheLastGripperCommand) {
  SetAll(Inputs(0));
  const LiveTick sent = Tick();
  ASSERT_EQ(sent.hold, HoldReason::kNone);
  const LiveTick held = Tick();  // inputs now 0.1 s old: fine; 0.2 s next
  ASSERT_EQ(held.hold, HoldReason::kNone);
  const LiveTick stale = Tick();
  ASSERT_EQ(stale.hold, HoldReason::kStale);
  const Command& c = stale.result.command;
  EXPECT_EQ(c.source, CommandSource::kHold);
  ASSERT_EQ(c.action_dim, 7);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(c.action[i], 0.0);
  EXPECT_EQ(c.action[6], held.result.command.action[6]);
  EXPECT_NE(c.action[6], 0.0);
}

TEST_F(LiveLoopTest, InvalidInputsHoldAndLeaveThePolicyAlone) {
  Inputs in(0);
  in.position[1] = std::numeric_limits<float>::quiet_NaN();
  SetAll(in);
  LiveTick t = Tick();
  EXPECT_EQ(t.hold, HoldReason::kInvalidInput);
  EXPECT_EQ(t.detail, "end-effector pose: position is not finite (nan)");

  in = Inputs(0);
  in.gripper = std::numeric_limits<float>::infinity();
  SetAll(in);
  t = Tick();
  EXPECT_EQ(t.hold, HoldReason::kInvalidInput);
  EXPECT_EQ(t.detail, "low-dim input 'gripper_pos'[0] is Inf");

  in = Inputs(0);
  in.quat = {0.f, 0.f, 0.5f, 0.5f};
  SetAll(in);
  t = Tick();
  EXPECT_EQ(t.hold, HoldReason::kInvalidInput);
  EXPECT_NE(t.detail.find("quaternion xyzw is not unit"), std::string::npos) << t.detail;

  in = Inputs(0);
  SetAll(in);
  ASSERT_TRUE(loop_->SetImage("image", ImageView{in.image.data(), 32, 64, 3, 0}, clock_.now).ok());
  t = Tick();
  EXPECT_EQ(t.hold, HoldReason::kInvalidInput);
  EXPECT_NE(t.detail.find("camera 'image': frame is 32x64x3"), std::string::npos) << t.detail;
  EXPECT_EQ(loop_->counters().count(HoldReason::kInvalidInput), 4);
  EXPECT_EQ(loop_->policy().tick(), 0);
}

TEST_F(LiveLoopTest, ARefusedSetHoldsUntilAGoodOne) {
  const Inputs in(0);
  SetAll(in);
  const float two[2] = {0.f, 0.f};
  const Status s = loop_->SetLowDim("gripper_pos", two, 2, clock_.now);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "input 'gripper_pos': got 2 values, the policy expects 1");
  LiveTick t = Tick();
  EXPECT_EQ(t.hold, HoldReason::kInvalidInput);
  EXPECT_EQ(t.detail, s.message());
  SetAll(in);
  t = Tick();
  EXPECT_EQ(t.hold, HoldReason::kNone) << t.detail;

  EXPECT_EQ(loop_->SetLowDim("nope", two, 1, 0.0).code(), StatusCode::kNotFound);
  EXPECT_EQ(loop_->SetImage("ee_position", in.View(in.image), 0.0).code(), StatusCode::kNotFound);
  EXPECT_EQ(loop_->SetLowDim("gripper_pos", &in.gripper, 1, NAN).code(),
            StatusCode::kInvalidArgument);
}

// A blob whose waypoint unnormalization overflows (every offset and scale of
// the config's waypoint_normalization 3.4e38, written over the digits in
// place): the output is not finite, so no command may be sent, and the step
// is undone.
TEST_F(LiveLoopTest, ANonFiniteOutputIsUnsafeAndUndone) {
  testing::Bytes blob = testing::ReadBytes(testing::Fixture("small_two_camera.hblob"));
  const std::string config = testing::ConfigText(blob);
  const size_t config_at = testing::Get<uint64_t>(blob, blob::kOffConfigOffset);
  const size_t map = config.find("\"waypoint_normalization\"");
  ASSERT_NE(map, std::string::npos);
  for (const std::string key : {"\"offset\": [", "\"scale\": ["}) {
    size_t p = config.find(key, map) + key.size();
    const size_t end = config.find(']', p);
    while (p < end) {
      while (config[p] == ' ') ++p;
      const size_t q = config.find_first_of(",]", p);
      ASSERT_GE(q - p, 6u) << config.substr(p, q - p);
      const std::string big = "3.4" + std::string(q - p - 6, '0') + "e38";
      std::memcpy(blob.data() + config_at + p, big.data(), big.size());
      p = q + 1;
    }
  }
  testing::Reseal(blob);
  std::unique_ptr<Policy> policy;
  ASSERT_TRUE(Policy::LoadFromMemory(blob.data(), blob.size(), {}, &policy).ok());
  LiveLoopOptions options;
  options.clock = &clock_;
  ASSERT_TRUE(LiveLoop::Create(std::move(policy), nullptr, options, &loop_).ok());
  SetAll(Inputs(0));
  PolicyState before, after;
  loop_->policy().SaveState(&before);
  const LiveTick t = Tick();
  loop_->policy().SaveState(&after);
  EXPECT_EQ(before.h, after.h);
  EXPECT_EQ(before.c, after.c);
  EXPECT_EQ(t.hold, HoldReason::kUnsafe);
  EXPECT_NE(t.detail.find("policy output waypoint["), std::string::npos) << t.detail;
  EXPECT_NE(t.detail.find("is not finite; no command should be sent"), std::string::npos)
      << t.detail;
  EXPECT_EQ(t.result.command.source, CommandSource::kHold);
  EXPECT_EQ(loop_->policy().tick(), 0);
  EXPECT_EQ(loop_->counters().count(HoldReason::kUnsafe), 1);
}

TEST_F(LiveLoopTest, ResetForgetsInputsAndCounters) {
  SetAll(Inputs(0));
  ASSERT_EQ(Tick().hold, HoldReason::kNone);
  loop_->Reset();
  EXPECT_EQ(loop_->counters().ticks, 0);
  EXPECT_EQ(loop_->policy().tick(), 0);
  EXPECT_EQ(Tick().hold, HoldReason::kStale);
}

TEST_F(LiveLoopTest, SetAndTickAllocateNothing) {
  const Inputs in(0);
  SetAll(in);
  ASSERT_EQ(Tick().hold, HoldReason::kNone);
  LiveTick t;
  bool all_committed = true;
  testing::StartCountingAllocations();
  for (int i = 0; i < 30; ++i) {
    SetAll(in);
    loop_->Tick(&t);
    all_committed &= t.hold == HoldReason::kNone;
    clock_.now += 0.1;
  }
  EXPECT_EQ(testing::StopCountingAllocations(), 0u);
  EXPECT_TRUE(all_committed);
}

TEST(LiveLoop, RefusesBadLimitsAndPoliciesWithoutAPose) {
  LiveLoopOptions options;
  options.deadline_s = 0.0;
  std::unique_ptr<LiveLoop> loop;
  Status s = LiveLoop::Create(LoadPolicy(), nullptr, options, &loop);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "live loop: deadline_s must be finite and > 0, got 0.000000");
  std::unique_ptr<Policy> gmm;
  ASSERT_TRUE(Policy::Load(testing::Fixture("small_gmm.hblob"), {}, &gmm).ok());
  s = LiveLoop::Create(std::move(gmm), nullptr, {}, &loop);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("no pose inputs (ee_position[3] + ee_orientation[4]"),
            std::string::npos)
      << s.message();
}

}  // namespace
}  // namespace hydra
