// Small builders for scenes in control tests.
#pragma once

#include <array>
#include <cmath>
#include <string>

#include "hydra/pose.h"
#include "hydra/scene.h"

namespace hydra::testing {

inline std::array<double, 4> AboutZ(double angle) {
  return {0.0, 0.0, std::sin(angle / 2), std::cos(angle / 2)};
}

inline Pose At(double x, double y, double z, std::array<double, 4> q = {0, 0, 0, 1}) {
  return {{x, y, z}, q};
}

inline ScenePart Box(const std::string& name, double sx, double sy, double sz, const Pose& pose) {
  ScenePart p;
  p.name = name;
  p.shape.type = ShapeType::kBox;
  p.shape.size = {sx, sy, sz};
  p.pose = pose;
  return p;
}

inline ScenePart Round(const std::string& name, ShapeType type, double radius, double length,
                       const Pose& pose) {
  ScenePart p;
  p.name = name;
  p.shape.type = type;
  p.shape.radius = radius;
  p.shape.length = length;
  p.pose = pose;
  return p;
}

// A 2 cm cube gripper centred on the controlled point.
inline Scene CubeGripperScene() {
  Scene s;
  s.gripper.push_back(Box("cube", 0.02, 0.02, 0.02, At(0, 0, 0)));
  return s;
}

}  // namespace hydra::testing
