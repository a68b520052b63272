"""Behaviour of the Python waypoint controller twin on its own."""
import numpy as np
import pytest

from models.waypoint_controller import WaypointController, WaypointControllerParams

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def test_position_step_is_clipped_to_the_cap_and_reached_at_the_target():
    c = WaypointController()
    action, reached = c.step([0, 0, 0], IDENTITY, [0.3, 0.4, 0.0], IDENTITY)
    np.testing.assert_allclose(action, [0.015, 0.02, 0, 0, 0, 0], atol=1e-15)
    assert reached is False
    action, reached = c.step([0, 0, 0], IDENTITY, [0.005, 0, 0], IDENTITY)
    np.testing.assert_allclose(action[:3], [0.005, 0, 0], atol=1e-15)
    assert reached is True


def test_rotation_step_is_capped_and_sign_invariant():
    c = WaypointController()
    half = 0.5  # target: 1 rad about z
    target = np.array([0.0, 0.0, np.sin(half), np.cos(half)])
    a1, _ = c.step([0, 0, 0], IDENTITY, [0, 0, 0], target)
    a2, _ = c.step([0, 0, 0], IDENTITY, [0, 0, 0], -target)
    np.testing.assert_allclose(a1, [0, 0, 0, 0, 0, 0.25], atol=1e-12)
    np.testing.assert_array_equal(a1, a2)


def test_sim_preset_normalizes_to_unit_range():
    c = WaypointController(WaypointControllerParams.sim())
    action, _ = c.step([0, 0, 0], IDENTITY, [1, 0, 0], [0, 0, 1, 0])
    np.testing.assert_allclose(action, [1, 0, 0, 0, 0, 1], atol=1e-12)


def test_batches_match_single_steps():
    rng = np.random.default_rng(3)
    pos, tpos = rng.normal(size=(2, 5, 3)) * 0.1
    quat, tquat = rng.normal(size=(2, 5, 4))
    quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
    tquat /= np.linalg.norm(tquat, axis=-1, keepdims=True)
    c = WaypointController()
    actions, reached = c.step(pos, quat, tpos, tquat)
    assert actions.shape == (5, 6) and reached.shape == (5,)
    for i in range(5):
        a, r = c.step(pos[i], quat[i], tpos[i], tquat[i])
        np.testing.assert_array_equal(a, actions[i])
        assert r == reached[i]


@pytest.mark.parametrize("bad", [
    dict(pos=[np.nan, 0, 0]),
    dict(quat=[0, 0, 0, 2.0]),
    dict(tquat=[0, 0, 0, 0]),
    dict(tpos=[0, 0]),
])
def test_bad_inputs_raise(bad):
    args = dict(pos=[0, 0, 0], quat=IDENTITY, tpos=[0, 0, 0], tquat=IDENTITY)
    args.update(bad)
    with pytest.raises(ValueError):
        WaypointController().step(args["pos"], args["quat"], args["tpos"], args["tquat"])


def test_bad_parameters_raise():
    with pytest.raises(ValueError, match="max_rot_step"):
        WaypointController(WaypointControllerParams(max_rot_step=0.0))
