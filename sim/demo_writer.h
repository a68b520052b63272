// One expert episode as the HYDRA authors' per-episode .npz
// (models/datasets/episode_npz.py): ee_position (T,3), ee_orientation (T,4)
// xyzw, gripper_pos (T,1), object (T,d), action (T,7), click_state (T,1),
// reward (T,1) (1 on ticks that end in success), done (T,) (1 on the last
// tick), rollout_timestep (T,); all float32.
#pragma once

#include <string>

#include "hydra/status.h"
#include "sim/expert.h"

namespace hydra::sim {

Status WriteDemoNpz(const std::string& path, const ExpertEpisode& episode);

}  // namespace hydra::sim
