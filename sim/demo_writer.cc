#include "sim/demo_writer.h"

#include <vector>

#include "io/npz.h"

namespace hydra::sim {

Status WriteDemoNpz(const std::string& path, const ExpertEpisode& episode) {
  const int64_t n = static_cast<int64_t>(episode.ticks.size());
  if (n == 0) return Status(StatusCode::kInvalidArgument, path + ": an empty episode");
  const int64_t d = static_cast<int64_t>(episode.ticks[0].observation.object.size());
  std::vector<float> pos, quat, grip, object, action, click, reward, done, timestep;
  for (int64_t t = 0; t < n; ++t) {
    const ExpertTick& k = episode.ticks[t];
    const Observation& o = k.observation;
    if (static_cast<int64_t>(o.object.size()) != d)
      return Status(StatusCode::kInvalidArgument,
                    path + ": object size changes within the episode");
    for (double v : o.ee.position) pos.push_back(static_cast<float>(v));
    for (double v : o.ee.quat_xyzw) quat.push_back(static_cast<float>(v));
    grip.push_back(static_cast<float>(o.gripper));
    for (double v : o.object) object.push_back(static_cast<float>(v));
    for (double v : k.action) action.push_back(static_cast<float>(v));
    click.push_back(k.click ? 1.0f : 0.0f);
    reward.push_back(k.success ? 1.0f : 0.0f);
    done.push_back(t == n - 1 ? 1.0f : 0.0f);
    timestep.push_back(static_cast<float>(t));
  }
  return WriteNpz(path, {{"ee_position", {n, 3}, &pos},
                         {"ee_orientation", {n, 4}, &quat},
                         {"gripper_pos", {n, 1}, &grip},
                         {"object", {n, d}, &object},
                         {"action", {n, 7}, &action},
                         {"click_state", {n, 1}, &click},
                         {"reward", {n, 1}, &reward},
                         {"done", {n}, &done},
                         {"rollout_timestep", {n}, &timestep}});
}

}  // namespace hydra::sim
