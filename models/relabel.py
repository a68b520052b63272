"""Clicks -> per-step modes m_t and waypoints w_t; sparse-step actions -> controller actions.

The paper's "Labeling Modes" algorithm (Appendix B), with c_{-1} = c_N = 0:

    m_t          = c_t & (c_{t-1} | c_{t+1})       sustained click -> dense (1)
    isolated     = !c_{t-1} & c_t & !c_{t+1}       a single click marks a waypoint
    start_dense  = !c_{t-1} & m_t                  the start of a dense period is a waypoint
    if isolated or start_dense:  w_{t_p..t-1} = p_t;  t_p = t
    elif m_t:                    w_t = p_{t+1};       t_p = t

Read literally, the last two lines leave w_t unset on a start_dense step and
let the next waypoint overwrite the last dense step's w_t = p_{t+1}. The text
(Sec. 4.1, App. B) says every dense step has w_t = p_{t+1}, and the comment
on t_p calls it "start of next sparse phase", so here every dense step
(start_dense included) gets p_{t+1} and t_p moves to t+1 after it.
Edge cases: sparse steps with no later waypoint (the tail of a demo, or a
demo with no clicks at all) target the final state p_{N-1}; a dense last
step, having no p_{t+1}, also targets p_{N-1}. (The authors'
relabel_by_mode.py gets the tail target by forcing a click on the last step,
which can also turn that step dense; here modes come from the clicks alone,
and two adjacent clicks are a two-step dense period, not merged into one
click as that script does.) Waypoint indices are returned so w_t = p[target[t]].
"""
from dataclasses import dataclass
from typing import Dict

import numpy as np

from models.datasets.episode import DatasetError


def label_modes(clicks):
    """clicks [N] (bool or 0/1) -> (modes int [N], target int [N]) with w_t = p[target[t]]."""
    c = np.asarray(clicks).reshape(-1) > 0
    n = len(c)
    prev = np.concatenate([[False], c[:-1]])
    nxt = np.concatenate([c[1:], [False]])
    modes = c & (prev | nxt)
    isolated = ~prev & c & ~nxt
    start_dense = ~prev & modes
    target = np.full(n, n - 1, dtype=np.int64)  # no later waypoint: the final state
    t_p = 0  # first step still waiting for its waypoint
    for t in range(n):
        if isolated[t] or start_dense[t]:
            target[t_p:t] = t
            t_p = t
        if modes[t]:
            target[t] = min(t + 1, n - 1)
            t_p = t + 1
    return modes.astype(np.int64), target


def waypoint_targets(pos, quat, target, gripper=None):
    """w_t = [pos, quat xyzw (, gripper)] of the state target[t] -> [N, 7 or 8]."""
    parts = [pos[target], quat[target]]
    if gripper is not None:
        parts.append(gripper.reshape(len(gripper), -1)[target])
    return np.concatenate(parts, axis=-1).astype(np.float32)


def relabel_actions(actions, pos, quat, waypoints, modes, controller):
    """Sparse steps: action[:6] = T(p_t, w_t), the waypoint controller's delta.

    Dense steps and the action dims past 6 (gripper) keep the demonstrated values."""
    out = np.array(actions, dtype=np.float32, copy=True)
    sparse = np.flatnonzero(np.asarray(modes) == 0)
    if len(sparse):
        a6, _ = controller.step(pos[sparse], quat[sparse], waypoints[sparse, :3], waypoints[sparse, 3:7])
        out[sparse, :6] = a6
    return out


def smooth_modes(modes, n):
    """Mode probabilities p(m_t): box kernel of odd size n, edges held (n = 1: unchanged)."""
    if n < 1 or n % 2 == 0:
        raise ValueError(f"mode smoothing kernel size must be odd and >= 1, got {n}")
    m = np.asarray(modes, dtype=np.float64)
    padded = np.pad(m, n // 2, mode="edge")
    return np.convolve(padded, np.full(n, 1.0 / n), mode="valid").astype(np.float32)


@dataclass
class ProprioKeys:
    """Observation keys holding the end-effector pose the waypoints are made of."""
    position: str = "ee_position"
    orientation: str = "ee_orientation"  # quaternion xyzw
    gripper: str = "gripper_pos"         # used only when waypoints carry a gripper value


@dataclass
class LabeledEpisode:
    name: str
    obs: Dict[str, np.ndarray]
    actions: np.ndarray      # [N, A], sparse steps relabeled
    modes: np.ndarray        # [N] 0 sparse / 1 dense
    mode_targets: np.ndarray  # [N] p(m_t = 1) after smoothing
    waypoints: np.ndarray    # [N, W] unnormalized w_t

    def __len__(self):
        return len(self.actions)


def relabel_episode(ep, controller, keys=ProprioKeys(), waypoint_gripper=False,
                    smoothing=1, dense_only=False):
    """Episode -> LabeledEpisode. dense_only (BC-RNN): every step dense, actions as demonstrated."""
    for key in (keys.position, keys.orientation) + ((keys.gripper,) if waypoint_gripper else ()):
        if key not in ep.obs:
            raise DatasetError(f"demo {ep.name}: key 'obs/{key}': missing, needed for waypoints")
    pos, quat = ep.obs[keys.position], ep.obs[keys.orientation]
    if pos.ndim != 2 or pos.shape[1] != 3 or quat.ndim != 2 or quat.shape[1] != 4:
        raise DatasetError(f"demo {ep.name}: keys 'obs/{keys.position}', 'obs/{keys.orientation}': "
                           f"need [N, 3] and [N, 4], got {pos.shape} and {quat.shape}")
    norm = np.linalg.norm(quat, axis=1)
    if np.any(np.abs(norm - 1) > 1e-3):
        t = int(np.argmax(np.abs(norm - 1) > 1e-3))
        raise DatasetError(f"demo {ep.name}: key 'obs/{keys.orientation}': quaternion at step {t} "
                           f"has norm {norm[t]:.4f}, expected unit xyzw")
    if dense_only:
        modes = np.ones(len(ep), dtype=np.int64)
        target = np.minimum(np.arange(len(ep)) + 1, len(ep) - 1)
    else:
        modes, target = label_modes(ep.clicks)
    gripper = ep.obs[keys.gripper] if waypoint_gripper else None
    waypoints = waypoint_targets(pos, quat, target, gripper)
    actions = relabel_actions(ep.actions, pos, quat, waypoints, modes, controller)
    return LabeledEpisode(ep.name, ep.obs, actions, modes, smooth_modes(modes, smoothing), waypoints)
