#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

#include "../fifo_guard.h"
#include "hydra/scene.h"

namespace hydra {
namespace {

const char* kFullScene = R"({
  "workspace": {"min": [-0.5, -0.5, 0.0], "max": [0.5, 0.5, 1.0]},
  "gripper": [
    {"name": "palm", "shape": "box", "size": [0.08, 0.2, 0.05]},
    {"name": "finger", "shape": "capsule", "radius": 0.01, "length": 0.04,
     "pose": {"position": [0, 0, -0.05], "quat_xyzw": [0, 0, 0, 1]}}
  ],
  "obstacles": [
    {"name": "table", "shape": "box", "size": [1, 1, 0.02],
     "pose": {"position": [0, 0, -0.01], "quat_xyzw": [0, 0, 0.7071067811865476, 0.7071067811865476]}},
    {"name": "ball", "shape": "sphere", "radius": 0.05},
    {"name": "can", "shape": "cylinder", "radius": 0.03, "length": 0.1},
    {"name": "post", "shape": "capsule", "radius": 0.02, "length": 0.3},
    {"name": "rock", "shape": "convex",
     "points": [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]}
  ]
})";

Status Parse(const std::string& text) {
  Scene scene;
  return ParseScene(text, &scene);
}

// The full scene with `from` replaced by `to` (first occurrence).
std::string Edit(const std::string& from, const std::string& to) {
  std::string s = kFullScene;
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

void ExpectError(const std::string& text, const std::string& needle) {
  const Status s = Parse(text);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find(needle), std::string::npos)
      << "wanted '" << needle << "' in: " << s.message();
}

TEST(SceneLoader, ParsesEveryShapePoseAndTheWorkspace) {
  Scene scene;
  const Status s = ParseScene(kFullScene, &scene);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(scene.gripper.size(), 2u);
  ASSERT_EQ(scene.obstacles.size(), 5u);
  ASSERT_TRUE(scene.workspace.has_value());
  EXPECT_EQ(scene.workspace->max[2], 1.0);
  EXPECT_EQ(scene.gripper[1].shape.type, ShapeType::kCapsule);
  EXPECT_EQ(scene.gripper[1].pose.position[2], -0.05);
  const ScenePart& table = scene.obstacles[0];
  EXPECT_EQ(table.name, "table");
  EXPECT_EQ(table.shape.size[2], 0.02);
  EXPECT_EQ(table.pose.quat_xyzw[2], 0.7071067811865476);  // read as x, y, z, w
  EXPECT_EQ(table.pose.quat_xyzw[0], 0.0);
  EXPECT_EQ(scene.obstacles[1].shape.type, ShapeType::kSphere);
  EXPECT_EQ(scene.obstacles[1].pose.quat_xyzw[3], 1.0);  // default pose: identity
  EXPECT_EQ(scene.obstacles[2].shape.length, 0.1);
  EXPECT_EQ(scene.obstacles[4].shape.type, ShapeType::kConvex);
  EXPECT_EQ(scene.obstacles[4].shape.points.size(), 4u);
}

TEST(SceneLoader, WorkspaceIsOptionalAndObstaclesMayBeEmpty) {
  Scene scene;
  const Status s = ParseScene(
      R"({"gripper": [{"name": "g", "shape": "sphere", "radius": 0.01}], "obstacles": []})",
      &scene);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_FALSE(scene.workspace.has_value());
  EXPECT_TRUE(scene.obstacles.empty());
}

TEST(SceneLoader, RejectsBadJson) {
  ExpectError(R"({"gripper": [}")", "bad JSON");
  ExpectError("", "bad JSON");
  ExpectError(Edit("\"radius\": 0.05}", "\"radius\": 0.05,}"), "bad JSON");
}

TEST(SceneLoader, RejectsUnknownShapesKeysAndMissingFields) {
  ExpectError(Edit("\"shape\": \"sphere\"", "\"shape\": \"torus\""),
              "obstacles[1].shape: unknown shape \"torus\"");
  ExpectError(Edit("\"radius\": 0.05", "\"radius\": 0.05, \"colour\": 1"),
              "unknown key \"colour\"");
  ExpectError(Edit("\"radius\": 0.05", "\"radius\": \"big\""),
              "obstacles[1].radius: expected a number");
  ExpectError(Edit("\"size\": [1, 1, 0.02]", "\"size\": [1, 1]"),
              "obstacles[0].size: expected an array of 3");
  ExpectError(Edit("{\"name\": \"ball\", ", "{"), "obstacles[1]: missing \"name\"");
  ExpectError(Edit("\"quat_xyzw\": [0, 0, 0, 1]", "\"quat\": [0, 0, 0, 1]"),
              "gripper[1].pose: unknown key \"quat\"");
  ExpectError(R"({"gripper": []})", "missing \"obstacles\"");
  ExpectError(R"({"gripper": [], "obstacles": [], "extra": 1})", "unknown key \"extra\"");
  ExpectError(R"([1, 2])", "expected an object");
}

TEST(SceneLoader, RejectsNonPositiveSizes) {
  ExpectError(Edit("[1, 1, 0.02]", "[1, -1, 0.02]"),
              "obstacles[0].size[1]: must be finite and > 0");
  ExpectError(Edit("\"radius\": 0.05", "\"radius\": 0"),
              "obstacles[1].radius: must be finite and > 0");
  ExpectError(Edit("\"length\": 0.1", "\"length\": -0.1"),
              "obstacles[2].length: must be finite and > 0");
}

TEST(SceneLoader, RejectsDuplicateNamesWithinAList) {
  ExpectError(Edit("\"name\": \"ball\"", "\"name\": \"table\""),
              "duplicate name \"table\" in obstacles");
  ExpectError(Edit("\"name\": \"finger\"", "\"name\": \"palm\""),
              "duplicate name \"palm\" in gripper");
  // The same name in the gripper and the obstacles is fine.
  EXPECT_TRUE(Parse(Edit("\"name\": \"ball\"", "\"name\": \"palm\"")).ok());
}

TEST(SceneLoader, RejectsBadPosesWorkspacesGrippersAndConvexPoints) {
  ExpectError(Edit("[0, 0, 0.7071067811865476, 0.7071067811865476]", "[0, 0, 1, 1]"),
              "obstacles[0].pose: quaternion xyzw is not unit");
  ExpectError(Edit("\"max\": [0.5, 0.5, 1.0]", "\"max\": [0.5, -0.5, 1.0]"),
              "workspace: need finite min < max on axis 1");
  ExpectError(Edit("[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]",
                   "[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0]]"),
              "obstacles[4].points: convex hull points are coplanar");
  ExpectError(Edit("[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]",
                   "[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]]"),
              "obstacles[4].points: convex hull needs 4 to 64 points");
  ExpectError(Edit("{\"name\": \"palm\", \"shape\": \"box\", \"size\": [0.08, 0.2, 0.05]}",
                   "{\"name\": \"palm\", \"shape\": \"convex\", \"points\": [[0, 0, 0], [0.1, 0, "
                   "0], [0, 0.1, 0], [0, 0, 0.1]]}"),
              "convex gripper parts are not supported");
  ExpectError(R"({"gripper": [], "obstacles": []})", "gripper: needs at least one part");
}

TEST(SceneLoader, LoadsFilesAndReportsUnreadableOnes) {
  const std::string path = ::testing::TempDir() + "scene_loader_test.json";
  std::ofstream(path) << kFullScene;
  Scene scene;
  const Status ok = LoadSceneFile(path, &scene);
  EXPECT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(scene.obstacles.size(), 5u);
  std::remove(path.c_str());
  const Status missing = LoadSceneFile(path, &scene);
  EXPECT_EQ(missing.code(), StatusCode::kIoError);
  EXPECT_NE(missing.message().find(path), std::string::npos);
}

TEST(SceneLoader, NamedPipeIsAnErrorNotAHang) {
  const Status s = testing::ReadFromFifo(::testing::TempDir() + "scene_loader_fifo.json",
                                         [](const std::string& path) {
                                           Scene scene;
                                           return LoadSceneFile(path, &scene);
                                         });
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(s.message().find("is a named pipe (FIFO), not a regular file"), std::string::npos)
      << s.message();
}

// A scene of `n` unit boxes named b0, b1, ...
std::string ManyBoxes(size_t n) {
  std::string s =
      R"({"gripper": [{"name": "g", "shape": "box", "size": [1, 1, 1]}], "obstacles": [)";
  for (size_t i = 0; i < n; ++i)
    s += (i ? "," : "") + std::string(R"({"name":"b)") + std::to_string(i) +
         R"(","shape":"box","size":[1,1,1]})";
  return s + "]}";
}

TEST(SceneLoader, ObstacleCountIsCapped) {
  Scene scene;
  const Status ok = ParseScene(ManyBoxes(kMaxObstacles), &scene);
  EXPECT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(scene.obstacles.size(), kMaxObstacles);
  ExpectError(ManyBoxes(kMaxObstacles + 1), "obstacles: 10001 parts, more than the 10000 allowed");
  scene.obstacles.resize(kMaxObstacles + 1, scene.obstacles[0]);
  EXPECT_NE(ValidateScene(scene).message().find("more than the 10000 allowed"), std::string::npos);
}

// The issue's input: 10^6 boxes (about 40 MB) is refused by its size, at once.
TEST(SceneLoader, MillionBoxSceneFileIsRefusedQuickly) {
  const std::string path = ::testing::TempDir() + "scene_loader_million.json";
  const std::string text = ManyBoxes(1000000);
  ASSERT_GT(text.size(), kMaxSceneFileBytes);
  std::ofstream(path) << text;
  const auto start = std::chrono::steady_clock::now();
  Scene scene;
  const Status file = LoadSceneFile(path, &scene);
  const Status parse = ParseScene(text, &scene);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::remove(path.c_str());
  EXPECT_EQ(file.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(file.message().find("more than the 8388608 allowed"), std::string::npos)
      << file.message();
  EXPECT_NE(parse.message().find("scene: " + std::to_string(text.size()) +
                                 " bytes of JSON, more than the 8388608 allowed"),
            std::string::npos)
      << parse.message();
  EXPECT_LT(seconds, 1.0);
}

TEST(SceneLoader, NamesMustBeValidUtf8) {
  ExpectError(Edit("\"ball\"", "\"b\xffll\""), "obstacles[1].name: is not valid UTF-8 (byte 1)");
  ExpectError(Edit("\"palm\"", "\"\xc0\xafpalm\""), "gripper[0].name: is not valid UTF-8 (byte 0)");
  ExpectError(Edit("\"can\"", "\"can\xed\xa0\x80\""),
              "obstacles[2].name: is not valid UTF-8 (byte 3)");
  ExpectError(Edit("\"post\"", "\"post\xe2\x82\""),
              "obstacles[3].name: is not valid UTF-8 (byte 4)");
  // Multi-byte characters, raw or escaped, are fine.
  EXPECT_TRUE(Parse(Edit("\"ball\"", "\"b\xc3\xa4ll \xf0\x9f\x8e\xb1 \\u00e9\"")).ok());
}

}  // namespace
}  // namespace hydra
