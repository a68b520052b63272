// The scripted demonstrator: a simulated human who moves the gripper with the
// runtime's action layout and holds a button the way the paper's annotators
// did (models/synthetic_demos.py is its kinematic twin):
//
//   sparse phases  free-space reaches: curved paths through a random via point
//                  on either side, random speed, hand tremor, now and then a
//                  hesitation; the button is up, or pressed once on the tick
//                  the human wants a waypoint (after the lift)
//   dense phases   contact: slow corrective servoing on the observed object,
//                  grasp, lift, place / insert, release; the button is held
//
// It reads only the observation (and its own plan) and acts through
// TaskEnv::Step. Clicks become modes as in models/relabel.py: a held button
// (>= 2 consecutive ticks) is dense, an isolated click a waypoint.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "hydra/status.h"
#include "sim/task_env.h"

namespace hydra::sim {

struct ExpertTick {
  Observation observation;  // before the action
  std::array<double, kActionDim> action{};
  bool click = false;
  bool success = false;  // Success() after the action
};

struct ExpertEpisode {
  std::vector<ExpertTick> ticks;
  bool success = false;  // Success() at the end
  int dense_ticks = 0;   // ticks labelled dense by the click rule
};

// Resets `env` with `seed` (no perturbation) and demonstrates its task; the
// expert's own noise comes from the same seed. kInvalidArgument for a task it
// does not know; a failed attempt is Ok with success false.
Status RunExpert(TaskEnv* env, uint64_t seed, ExpertEpisode* out);

// The click rule of models/relabel.py: tick t is dense when clicked and a
// neighbour is clicked.
std::vector<bool> DenseTicks(const std::vector<bool>& clicks);

}  // namespace hydra::sim
