#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "util/json.h"

namespace hydra::tools {
namespace {

const char* kScene = R"({
  "workspace": {"min": [-2, -2, -2], "max": [2, 2, 2]},
  "gripper": [{"name": "cube", "shape": "box", "size": [0.02, 0.02, 0.02]}],
  "obstacles": [
    {"name": "wall \"A\"", "shape": "box", "size": [0.01, 1, 1],
     "pose": {"position": [0.5, 0, 0], "quat_xyzw": [0, 0, 0, 1]}},
    {"name": "block", "shape": "box", "size": [0.1, 0.1, 0.1],
     "pose": {"position": [0.55, 1.5, 0], "quat_xyzw": [0, 0, 0, 1]}}
  ]
})";

struct CommandRun {
  int code;
  std::string out, err;
};

class SegmentCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = ::testing::TempDir() + "segment_command_test_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".json";
    std::ofstream(scene_) << kScene;
  }
  void TearDown() override { std::remove(scene_.c_str()); }

  // Runs `hydra-rt segment` with the given arguments after the subcommand name.
  CommandRun Segment(std::vector<std::string> args) {
    args.insert(args.begin(), {"hydra-rt", "segment"});
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    CLI::App app("test", "hydra-rt");
    int exit_code = -1;
    AddSegmentCommand(&app, &exit_code);
    ::testing::internal::CaptureStdout();
    ::testing::internal::CaptureStderr();
    const int code = RunCli(&app, static_cast<int>(argv.size()), argv.data(), &exit_code);
    std::fflush(stdout);
    std::fflush(stderr);
    CommandRun r{code, ::testing::internal::GetCapturedStdout(),
                 ::testing::internal::GetCapturedStderr()};
    return r;
  }

  // Parses the one JSON object printed and checks its exact key set.
  json::Value Result(const CommandRun& r) {
    EXPECT_EQ(r.code, 0) << r.err;
    json::Value v;
    const Status s = json::Parse(r.out, &v);
    EXPECT_TRUE(s.ok()) << s.message() << " in: " << r.out;
    std::vector<std::string> keys;
    for (const auto& m : v.members()) keys.push_back(m.first);
    EXPECT_EQ(keys,
              (std::vector<std::string>{"collides", "time_of_contact", "obstacle", "verdict"}));
    return v;
  }

  void ExpectBadInput(const std::vector<std::string>& args, const std::string& needle) {
    const CommandRun r = Segment(args);
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "wanted '" << needle << "' in: " << r.err;
  }

  std::string scene_;
};

const std::vector<std::string> kFrom = {"--from", "0", "0", "0", "0", "0", "0", "1"};
const std::vector<std::string> kTo = {"--to", "1", "0", "0", "0", "0", "0", "1"};

std::vector<std::string> Args(std::initializer_list<std::vector<std::string>> parts) {
  std::vector<std::string> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

TEST_F(SegmentCommandTest, ReportsTheWallHitWithTimeAndName) {
  const json::Value v = Result(Segment(Args({{scene_}, kFrom, kTo})));
  EXPECT_TRUE(v.Find("collides")->as_bool());
  EXPECT_NEAR(v.Find("time_of_contact")->as_number(), 0.485, 1e-3);
  EXPECT_EQ(v.Find("obstacle")->as_string(), "wall \"A\"");
  EXPECT_EQ(v.Find("verdict")->as_string(), "collision");
}

TEST_F(SegmentCommandTest, FreeSegmentHasTimeOneAndNullObstacle) {
  const json::Value v = Result(Segment(
      Args({kFrom, {"--to", "0", "0.4", "0", "0", "0", "0.7071068", "0.7071068"}, {scene_}})));
  EXPECT_FALSE(v.Find("collides")->as_bool());
  EXPECT_EQ(v.Find("time_of_contact")->as_number(), 1.0);
  EXPECT_TRUE(v.Find("obstacle")->is_null());
  EXPECT_EQ(v.Find("verdict")->as_string(), "free");
}

TEST_F(SegmentCommandTest, MarginInflatesTheGripper) {
  // Ends with the cube's front face 1 mm short of the block (face at x = 0.5).
  const auto args = Args({{scene_},
                          {"--from", "0", "1.5", "0", "0", "0", "0", "1"},
                          {"--to", "0.489", "1.5", "0", "0", "0", "0", "1"}});
  EXPECT_FALSE(Result(Segment(args)).Find("collides")->as_bool());
  auto padded = args;
  padded.insert(padded.end(), {"--margin", "0.005"});
  const json::Value v = Result(Segment(padded));
  EXPECT_TRUE(v.Find("collides")->as_bool());
  EXPECT_EQ(v.Find("obstacle")->as_string(), "block");
}

TEST_F(SegmentCommandTest, LeavingTheWorkspaceIsUnsafe) {
  const json::Value v = Result(Segment(Args({{scene_},
                                             {"--from", "0", "-1", "0", "0", "0", "0", "1"},
                                             {"--to", "0", "-3", "0", "0", "0", "0", "1"}})));
  EXPECT_TRUE(v.Find("collides")->as_bool());
  EXPECT_EQ(v.Find("verdict")->as_string(), "outside_workspace");
  EXPECT_DOUBLE_EQ(v.Find("time_of_contact")->as_number(), 0.5);
  EXPECT_TRUE(v.Find("obstacle")->is_null());
}

// The issue's input: an end 1e300 m away inside a +-2 m workspace leaves the
// workspace; it does not start in contact (FCL's bound on such a motion is
// 1e300 m, so a contact check over all of it reports touching at t = 0).
TEST_F(SegmentCommandTest, FarEndLeavesTheWorkspaceRatherThanStartingInContact) {
  const json::Value v =
      Result(Segment(Args({{scene_}, kFrom, {"--to", "-1e300", "0", "0", "0", "0", "0", "1"}})));
  EXPECT_EQ(v.Find("verdict")->as_string(), "outside_workspace");
  EXPECT_TRUE(v.Find("collides")->as_bool());
  EXPECT_DOUBLE_EQ(v.Find("time_of_contact")->as_number(), 2e-300);
  EXPECT_TRUE(v.Find("obstacle")->is_null());
  // Towards the wall (x = 0.5): it is hit before the exit at x = 2.
  const json::Value hit =
      Result(Segment(Args({{scene_}, kFrom, {"--to", "1e300", "0", "0", "0", "0", "0", "1"}})));
  EXPECT_EQ(hit.Find("verdict")->as_string(), "collision");
  EXPECT_EQ(hit.Find("obstacle")->as_string(), "wall \"A\"");
  EXPECT_NEAR(hit.Find("time_of_contact")->as_number() * 1e300, 0.485, 1e-3);
}

TEST_F(SegmentCommandTest, BadInputExitsTwoWithAMessage) {
  ExpectBadInput(Args({{scene_}, kFrom}), "--to is required");
  ExpectBadInput(Args({kFrom, kTo}), "missing SCENE.json");
  ExpectBadInput(Args({{scene_}, kTo, {"--from", "0", "0", "0", "0", "0", "1"}}),
                 "--from: At least 7 required but received 6");
  ExpectBadInput(Args({{scene_}, kFrom, {"--to", "1", "x", "0", "0", "0", "0", "1"}}),
                 "'x' is not a finite number");
  ExpectBadInput(Args({{scene_}, kFrom, {"--to", "1", "nan", "0", "0", "0", "0", "1"}}),
                 "'nan' is not a finite number");
  ExpectBadInput(Args({{scene_}, kFrom, {"--to", "1", "inf", "0", "0", "0", "0", "1"}}),
                 "'inf' is not a finite number");
  ExpectBadInput(Args({{scene_}, kFrom, {"--to", "1", "0", "0", "0", "0", "0", "2"}}),
                 "--to: quaternion xyzw is not unit");
  ExpectBadInput(Args({{scene_}, kFrom, kTo, {"--margin", "-0.1"}}), "--margin: '-0.1' is below 0");
  ExpectBadInput(Args({{scene_}, kFrom, kTo, {"--margin"}}), "--margin: 1 required");
  ExpectBadInput(Args({{scene_}, kFrom, kTo, {"--speed", "2"}}), "not expected: 2 --speed");
  ExpectBadInput(Args({{scene_}, {"other.json"}, kFrom, kTo}), "not expected: other.json");
  ExpectBadInput(Args({{scene_ + ".missing"}, kFrom, kTo}), "cannot open");
}

TEST_F(SegmentCommandTest, BadScenesExitTwo) {
  const struct {
    const char* text;
    const char* needle;
  } cases[] = {
      {"{\"gripper\": [", "bad JSON"},
      {R"({"gripper": [{"name": "g", "shape": "cone", "radius": 1}], "obstacles": []})",
       "unknown shape \"cone\""},
      {R"({"gripper": [{"name": "g", "shape": "sphere", "radius": -1}], "obstacles": []})",
       "gripper[0].radius: must be finite and > 0"},
      {R"({"gripper": [{"name": "g", "shape": "sphere", "radius": 1}], "obstacles": [
           {"name": "a", "shape": "sphere", "radius": 1}, {"name": "a", "shape": "sphere", "radius": 1}]})",
       "duplicate name \"a\""},
  };
  for (const auto& c : cases) {
    std::ofstream(scene_) << c.text;
    ExpectBadInput(Args({{scene_}, kFrom, kTo}), c.needle);
  }
}

TEST_F(SegmentCommandTest, HelpGoesToStdout) {
  const CommandRun r = Segment({"--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("Exit codes: 0 the check ran"), std::string::npos);
  EXPECT_NE(r.out.find("Usage: hydra-rt segment [OPTIONS] [SCENE]"), std::string::npos);
}

}  // namespace
}  // namespace hydra::tools
