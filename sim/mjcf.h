// MJCF text for the sim's models, built in code (an installed binary needs no
// data files), and loading it through MuJoCo's virtual file system.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "hydra/scene.h"
#include "hydra/status.h"

namespace hydra::sim {

// A box geom: the shape MuJoCo collides with and, for static geometry and the
// gripper, the same box as a hydra::ScenePart.
struct BoxGeom {
  std::string name;
  std::array<double, 3> half{};  // half side lengths (MuJoCo's "size")
  std::array<double, 3> pos{};   // in the parent body's frame
  double yaw = 0.0;              // about the parent's z
};

// `<geom type="box" .../>` with `extra` attributes appended (e.g. friction).
std::string BoxGeomXml(const BoxGeom& box, const std::string& extra = "");

// xyzw quaternion of a rotation by yaw about z.
std::array<double, 4> YawQuat(double yaw);

// The box as a scene part in the frame of a body at (position, yaw about z).
ScenePart BoxPart(const BoxGeom& box, const std::array<double, 3>& body_position = {},
                  double body_yaw = 0.0);

// Compiles MJCF text (no files) into a model; kUnsupported with MuJoCo's message.
Status LoadModelFromXml(const std::string& xml, mjModel** out);

}  // namespace hydra::sim
