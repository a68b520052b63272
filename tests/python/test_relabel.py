"""Click sequences -> exact m_t and w_t (the paper's Labeling Modes algorithm)."""
import numpy as np
import pytest

from models.relabel import label_modes, smooth_modes, waypoint_targets

CASES = {
    # name: (clicks, m_t, index of the state w_t is taken from)
    "isolated click": ([0, 0, 1, 0, 0, 0],
                       [0, 0, 0, 0, 0, 0],
                       [2, 2, 5, 5, 5, 5]),
    "sustained click": ([0, 0, 1, 1, 1, 0, 0],
                        [0, 0, 1, 1, 1, 0, 0],
                        [2, 2, 3, 4, 5, 6, 6]),
    "two adjacent clicks are a dense period": ([0, 1, 1, 0, 0],
                                               [0, 1, 1, 0, 0],
                                               [1, 2, 3, 4, 4]),
    "isolated clicks one step apart": ([0, 1, 0, 1, 0],
                                       [0, 0, 0, 0, 0],
                                       [1, 3, 3, 4, 4]),
    "click at the first step": ([1, 0, 0, 1, 0],
                                [0, 0, 0, 0, 0],
                                [3, 3, 3, 4, 4]),
    "dense from the first step": ([1, 1, 0, 0],
                                  [1, 1, 0, 0],
                                  [1, 2, 3, 3]),
    "click at the last step": ([0, 0, 0, 1],
                               [0, 0, 0, 0],
                               [3, 3, 3, 3]),
    "dense to the last step": ([0, 0, 1, 1],
                               [0, 0, 1, 1],
                               [2, 2, 3, 3]),
    "no clicks": ([0, 0, 0, 0, 0],
                  [0, 0, 0, 0, 0],
                  [4, 4, 4, 4, 4]),
    "one-step episode, clicked": ([1], [0], [0]),
    "reach, grasp, waypoint, reach, insert": (
        [0, 0, 0, 1, 1, 1, 0, 0, 1, 0, 0, 1, 1],
        [0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 1, 1],
        [3, 3, 3, 4, 5, 6, 8, 8, 11, 11, 11, 12, 12]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_modes_and_waypoint_indices(name):
    clicks, modes, target = CASES[name]
    m, tgt = label_modes(np.array(clicks))
    assert m.tolist() == modes
    assert tgt.tolist() == target


def test_waypoints_are_the_states_at_the_target_steps():
    clicks, _, target = CASES["reach, grasp, waypoint, reach, insert"]
    n = len(clicks)
    pos = np.arange(3 * n, dtype=np.float32).reshape(n, 3)
    quat = np.tile(np.array([0.0, 0.0, 0.0, 1.0], np.float32), (n, 1))
    quat[:, 0] = np.arange(n) / 100.0  # distinct per step (normalization is not relabeling's job)
    grip = np.arange(n, dtype=np.float32).reshape(n, 1) * 10
    _, tgt = label_modes(np.array(clicks, dtype=bool).reshape(n, 1))
    w = waypoint_targets(pos, quat, tgt, grip)
    assert w.shape == (n, 8)
    for t in range(n):
        np.testing.assert_array_equal(w[t], np.concatenate([pos[target[t]], quat[target[t]], grip[target[t]]]))
    assert waypoint_targets(pos, quat, tgt).shape == (n, 7)


def literal_algorithm(c):
    """The paper's pseudo-code line by line; unset entries stay -1."""
    n = len(c)
    cc = lambda t: bool(c[t]) if 0 <= t < n else False
    w = np.full(n, -1)
    t_p = 0
    for t in range(n):
        m = cc(t) and (cc(t - 1) or cc(t + 1))
        isolated = not cc(t - 1) and cc(t) and not cc(t + 1)
        start_dense = not cc(t - 1) and m
        if isolated or start_dense:
            w[t_p:t] = t
            t_p = t
        elif m:
            w[t] = t + 1
            t_p = t
    return w


def test_sparse_steps_match_the_literal_pseudo_code_on_random_clicks():
    rng = np.random.default_rng(0)
    for _ in range(300):
        c = rng.random(rng.integers(1, 30)) < rng.uniform(0.1, 0.7)
        modes, tgt = label_modes(c)
        literal = literal_algorithm(c)
        sparse_with_later_waypoint = (modes == 0) & (literal >= 0)
        np.testing.assert_array_equal(tgt[sparse_with_later_waypoint], literal[sparse_with_later_waypoint])
        dense = np.flatnonzero(modes == 1)
        np.testing.assert_array_equal(tgt[dense], np.minimum(dense + 1, len(c) - 1))


def test_mode_smoothing_box_kernel():
    np.testing.assert_allclose(smooth_modes([0, 0, 0, 1, 1, 1], 3), [0, 0, 1 / 3, 2 / 3, 1, 1], rtol=1e-6)
    np.testing.assert_array_equal(smooth_modes([0, 1, 1, 0], 1), [0, 1, 1, 0])
    with pytest.raises(ValueError, match="odd"):
        smooth_modes([0, 1], 2)


def test_sparse_actions_come_from_the_waypoint_controller():
    from models.relabel import relabel_actions
    from models.waypoint_controller import WaypointController
    clicks = np.array([0, 0, 0, 1, 1, 1, 0, 1, 0, 0], dtype=bool)
    n = len(clicks)
    rng = np.random.default_rng(1)
    pos = np.cumsum(rng.normal(0, 0.01, (n, 3)), axis=0)
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    actions = rng.uniform(-1, 1, (n, 7)).astype(np.float32)
    modes, target = label_modes(clicks)
    w = waypoint_targets(pos, quat, target)
    ctrl = WaypointController()
    out = relabel_actions(actions, pos, quat, w, modes, ctrl)
    for t in range(n):
        if modes[t]:
            np.testing.assert_array_equal(out[t], actions[t])
        else:
            a6, _ = ctrl.step(pos[t], quat[t], pos[target[t]], quat[target[t]])
            np.testing.assert_allclose(out[t, :6], a6, rtol=1e-6, atol=1e-7)
            assert out[t, 6] == actions[t, 6]  # the gripper command is the demonstrator's
    assert np.abs(out[modes == 0, :6] - actions[modes == 0, :6]).max() > 0.1


def test_relabel_episode_names_demo_and_key_on_bad_proprio():
    from models.datasets.episode import DatasetError, Episode
    from models.relabel import relabel_episode
    from models.waypoint_controller import WaypointController
    n = 4
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    quat[2] = [0.0, 0.0, 0.0, 2.0]
    ep = Episode("demo_7", {"ee_position": np.zeros((n, 3)), "ee_orientation": quat},
                 np.zeros((n, 7)), np.zeros(n, bool))
    with pytest.raises(DatasetError, match="demo demo_7: key 'obs/ee_orientation': quaternion at step 2"):
        relabel_episode(ep, WaypointController())
    del ep.obs["ee_position"]
    with pytest.raises(DatasetError, match="demo demo_7: key 'obs/ee_position': missing"):
        relabel_episode(ep, WaypointController())
