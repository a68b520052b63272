// Runs the C++ WaypointController on cases read from stdin, one per line:
//   max_pos_step max_rot_step pos_tol rot_tol normalized pos_scale rot_scale
//   px py pz qx qy qz qw  tx ty tz tqx tqy tqz tqw
// and prints one line per case: "ok a0 .. a5 reached" (%.17g) or "error MSG".
// Used by tests/python/test_waypoint_controller_parity.py.
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>

#include "hydra/waypoint_controller.h"

int main() {
  std::string line;
  while (std::getline(std::cin, line)) {
    std::istringstream in(line);
    double v[21];
    int n = 0;
    std::string token;
    while (n < 21 && in >> token) v[n++] = std::strtod(token.c_str(), nullptr);
    if (n != 21) {
      std::printf("error expected 21 numbers, got %d\n", n);
      continue;
    }
    hydra::WaypointControllerParams params;
    params.max_pos_step = v[0];
    params.max_rot_step = v[1];
    params.pos_tolerance = v[2];
    params.rot_tolerance = v[3];
    params.normalized_output = v[4] != 0.0;
    params.pos_scale = v[5];
    params.rot_scale = v[6];
    const hydra::Pose current{{v[7], v[8], v[9]}, {v[10], v[11], v[12], v[13]}};
    const hydra::Pose target{{v[14], v[15], v[16]}, {v[17], v[18], v[19], v[20]}};
    hydra::WaypointController controller;
    hydra::ControllerStep step;
    hydra::Status s = hydra::WaypointController::Create(params, &controller);
    if (s.ok()) s = controller.Step(current, target, &step);
    if (!s.ok()) {
      std::printf("error %s\n", s.message().c_str());
      continue;
    }
    std::printf("ok");
    for (double a : step.action) std::printf(" %.17g", a);
    std::printf(" %d\n", step.reached ? 1 : 0);
  }
  return 0;
}
