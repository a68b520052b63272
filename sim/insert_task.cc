// "insert": robomimic's Square: pick a square nut by its handle and drop it
// over a square post (3 cm post in a 3.7 cm hole: 3.5 mm clearance a side,
// so the nut's yaw must match the post's, modulo a quarter turn).
#include <cmath>

#include "sim/gripper_env.h"

namespace hydra::sim {
namespace {

constexpr double kHoleHalf = 0.0185;
constexpr double kBarHalf = 0.005;   // half width of the frame's bars
constexpr double kNutHalfZ = 0.01;   // the nut is 2 cm thick
constexpr double kPostHalf = 0.015;  // 3 cm square
constexpr double kPostHalfHeight = 0.04;

}  // namespace

TaskSpec InsertSpec() {
  TaskSpec spec;
  spec.name = "insert";
  spec.step_limit = 400;
  const double c = kHoleHalf + kBarHalf, outer = kHoleHalf + 2 * kBarHalf;
  spec.object_boxes = {
      {"nut_px", {kBarHalf, outer, kNutHalfZ}, {c, 0, 0}},
      {"nut_nx", {kBarHalf, outer, kNutHalfZ}, {-c, 0, 0}},
      {"nut_py", {kHoleHalf, kBarHalf, kNutHalfZ}, {0, c, 0}},
      {"nut_ny", {kHoleHalf, kBarHalf, kNutHalfZ}, {0, -c, 0}},
      {"nut_handle", {0.02, 0.01, kNutHalfZ}, {outer + 0.02, 0, 0}},
  };
  spec.object_geom_extra = "friction=\"1 0.005 0.0001\" density=\"1000\" rgba=\"0.8 0.6 0.1 1\"";
  spec.fixture_boxes = {{"post", {kPostHalf, kPostHalf, kPostHalfHeight}, {0, 0, kPostHalfHeight}}};
  spec.place = [](Rng* rng) {
    Placement p;
    const double side = rng->Sign();  // the post on +y or -y, the nut opposite
    p.object_position = {rng->Uniform(0.38, 0.58), -side * rng->Uniform(0.15, 0.28), kNutHalfZ};
    p.object_yaw = rng->Uniform(-0.8, 0.8);
    p.fixture_position = {rng->Uniform(0.4, 0.6), side * rng->Uniform(0.15, 0.28), 0.0};
    p.fixture_yaw = rng->Uniform(-0.4, 0.4);
    PlaceGripperStart(rng, &p);
    return p;
  };
  // The nut lies flat around the post and the gripper has let go.
  spec.success = [](const TaskState& s) {
    const double dx = s.object_position[0] - s.fixture_position[0];
    const double dy = s.object_position[1] - s.fixture_position[1];
    return std::hypot(dx, dy) < 0.012 && s.object_position[2] < 0.02 && s.gripper < 0.3;
  };
  return spec;
}

}  // namespace hydra::sim
