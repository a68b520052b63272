// Scene: the known geometry a SegmentChecker checks waypoint segments against,
// and the gripper swept along them. Loaded from JSON:
//
//   {
//     "workspace": {"min": [x, y, z], "max": [x, y, z]},   optional, bounds the
//                                                         controlled point (m)
//     "gripper":   [part, ...],     at least one; poses in the end-effector frame,
//                                   whose origin is the controlled point
//     "obstacles": [part, ...]      poses in the world frame
//   }
//   part: {"name": "table", "shape": "box", "size": [sx, sy, sz],
//          "pose": {"position": [x, y, z], "quat_xyzw": [x, y, z, w]}}
//     "pose" is optional (identity). Shapes and their fields:
//       box       "size": full side lengths along local x, y, z
//       sphere    "radius"
//       capsule   "radius", "length" (between the end-sphere centres, local z)
//       cylinder  "radius", "length" (local z, centred)
//       convex    "points": [[x, y, z], ...], 4 to kMaxConvexPoints points in the
//                 local frame; the part is their convex hull (obstacles only:
//                 gripper parts are inflated by the safety margin, which only
//                 the four primitives support exactly)
//
// Limits: at most kMaxGripperParts gripper parts and kMaxObstacles obstacles
// (a 10,000-box scene loads, sets up and checks a segment in ~0.2 s on a
// Zen 3 core), and JSON text (a scene file) of at most kMaxSceneFileBytes.
//
// Error contract: nothing throws. Parse/Load fail with kInvalidArgument naming
// the JSON path of the first problem (bad JSON, unknown key, missing field,
// wrong type, unknown shape, non-positive or non-finite size, non-unit
// quaternion, empty, non-UTF-8 or duplicate name within gripper or obstacles,
// flat or oversized convex point set, workspace min >= max, too many parts)
// and Load for a file over kMaxSceneFileBytes; Load fails with kIoError when
// the file cannot be read or is not a regular file (a FIFO, directory or
// device is refused, never waited on).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hydra/export.h"
#include "hydra/pose.h"
#include "hydra/status.h"

namespace hydra {

enum class ShapeType { kBox, kSphere, kCapsule, kCylinder, kConvex };

// "box", "sphere", "capsule", "cylinder", "convex".
HYDRA_API const char* ShapeTypeName(ShapeType type);

constexpr int kMaxConvexPoints = 64;
constexpr size_t kMaxGripperParts = 64;
constexpr size_t kMaxObstacles = 10000;
constexpr uint64_t kMaxSceneFileBytes = uint64_t{8} << 20;  // 8 MiB

struct Shape {
  ShapeType type = ShapeType::kBox;
  std::array<double, 3> size{};               // box
  double radius = 0.0;                        // sphere, capsule, cylinder
  double length = 0.0;                        // capsule, cylinder
  std::vector<std::array<double, 3>> points;  // convex
};

struct ScenePart {
  std::string name;
  Shape shape;
  Pose pose;
};

struct Workspace {
  std::array<double, 3> min{};
  std::array<double, 3> max{};
};

struct Scene {
  std::vector<ScenePart> gripper;
  std::vector<ScenePart> obstacles;
  std::optional<Workspace> workspace;
};

HYDRA_API Status ParseScene(std::string_view json_text, Scene* out);
HYDRA_API Status LoadSceneFile(const std::string& path, Scene* out);

// The semantic checks Parse applies, for scenes built in code.
HYDRA_API Status ValidateScene(const Scene& scene);

}  // namespace hydra
