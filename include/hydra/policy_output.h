// PolicyOutput: what one policy step predicts. Plain data, no ownership.
#pragma once

#include <array>

namespace hydra {

// Mode indices: the paper's m_t. 0 = sparse (go to the waypoint), 1 = dense.
constexpr int kModeSparse = 0;
constexpr int kModeDense = 1;

constexpr int kMaxActionDim = 16;

struct PolicyOutput {
  // Mode head (absent in BC-RNN style policies: has_mode == false).
  bool has_mode = false;
  std::array<float, 2> mode_logits{};  // [sparse, dense]

  // Dense action in robot units, e.g. [dpos(3), drot rpy(3), gripper(1)]:
  // the head's tanh output through the blob's action normalization, if any.
  int action_dim = 0;
  std::array<float, kMaxActionDim> action{};

  // SparseNet waypoint, unnormalized: position (m), unit quaternion xyzw, and
  // optionally a gripper command (has_waypoint_gripper).
  bool has_waypoint = false;
  std::array<float, 3> waypoint_position{};
  std::array<float, 4> waypoint_quat_xyzw{};
  bool has_waypoint_gripper = false;
  float waypoint_gripper = 0.f;

  // argmax of mode_logits; kModeDense when the policy has no mode head.
  int Mode() const {
    if (!has_mode) return kModeDense;
    return mode_logits[1] > mode_logits[0] ? kModeDense : kModeSparse;
  }
};

}  // namespace hydra
