// "transport": pick a 4.5 cm block on one side of the table and place it in a
// bin 32-60 cm away on the other side (walls 8 cm high, inside 14 x 14 cm).
#include <cmath>

#include "sim/gripper_env.h"

namespace hydra::sim {
namespace {

constexpr double kBlockHalf = 0.0225;
constexpr double kBinInnerHalf = 0.07;
constexpr double kWallHalfThick = 0.005;
constexpr double kWallHalfHeight = 0.04;

}  // namespace

TaskSpec TransportSpec() {
  TaskSpec spec;
  spec.name = "transport";
  spec.step_limit = 400;
  spec.object_boxes = {{"block", {kBlockHalf, kBlockHalf, kBlockHalf}, {}}};
  spec.object_geom_extra = "friction=\"1 0.005 0.0001\" density=\"1000\" rgba=\"0.8 0.2 0.2 1\"";
  const double w = kBinInnerHalf + kWallHalfThick;
  spec.fixture_boxes = {
      {"bin_wall_px",
       {kWallHalfThick, w + kWallHalfThick, kWallHalfHeight},
       {w, 0, kWallHalfHeight}},
      {"bin_wall_nx",
       {kWallHalfThick, w + kWallHalfThick, kWallHalfHeight},
       {-w, 0, kWallHalfHeight}},
      {"bin_wall_py", {kBinInnerHalf, kWallHalfThick, kWallHalfHeight}, {0, w, kWallHalfHeight}},
      {"bin_wall_ny", {kBinInnerHalf, kWallHalfThick, kWallHalfHeight}, {0, -w, kWallHalfHeight}},
  };
  spec.place = [](Rng* rng) {
    Placement p;
    const double side = rng->Sign();  // the bin on +y or -y, the block opposite
    p.object_position = {rng->Uniform(0.38, 0.62), -side * rng->Uniform(0.15, 0.3), kBlockHalf};
    p.object_yaw = rng->Uniform(-M_PI / 4, M_PI / 4);
    p.fixture_position = {rng->Uniform(0.4, 0.6), side * rng->Uniform(0.17, 0.3), 0.0};
    p.fixture_yaw = rng->Uniform(-0.3, 0.3);
    PlaceGripperStart(rng, &p);
    return p;
  };
  // The block rests inside the bin's walls and the gripper has let go.
  spec.success = [](const TaskState& s) {
    const double dx = s.object_position[0] - s.fixture_position[0];
    const double dy = s.object_position[1] - s.fixture_position[1];
    const double c = std::cos(s.fixture_yaw), sn = std::sin(s.fixture_yaw);
    const double lx = c * dx + sn * dy, ly = -sn * dx + c * dy;
    return std::abs(lx) < kBinInnerHalf && std::abs(ly) < kBinInnerHalf &&
           s.object_position[2] < 0.04 && s.gripper < 0.3;
  };
  return spec;
}

}  // namespace hydra::sim
