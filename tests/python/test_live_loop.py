"""hydra_rt.LiveLoop (python/hydra_rt_module.cc over hydra/live_loop.h) with a
scripted clock: committed ticks equal Policy.step + ModeMachine.tick by hand
(bitwise), and each hold reason reachable from inputs and the clock."""
import os

import numpy as np
import pytest

from exporter.reference import random_inputs
from hydra_binding import REPO, export_fixture, hydra_rt


SCENE = os.path.join(REPO, "tests/c/wall_scene.json")


class ScriptClock:
    """Each call returns `now`, then adds `per_read` (a step that takes time)."""

    def __init__(self):
        self.now, self.per_read = 100.0, 0.0

    def __call__(self):
        t = self.now
        self.now += self.per_read
        return t


@pytest.fixture(scope="module")
def blob_and_inputs(tmp_path_factory):
    cfg, blob = export_fixture(tmp_path_factory.mktemp("live"), "small_two_camera")
    inputs = random_inputs(cfg, 12, seed=4)
    inputs["ee_orientation"] = np.tile(np.float32([0, 0, 0, 1]), (12, 1))  # a unit pose
    return blob, inputs


def set_all(loop, inputs, t, stamp):
    for name, values in inputs.items():
        loop.set(name, values[t], stamp)


def test_committed_ticks_equal_the_policy_and_mode_machine_by_hand(blob_and_inputs):
    blob, inputs = blob_and_inputs
    clock = ScriptClock()
    scene = hydra_rt.Scene.load(SCENE)
    loop = hydra_rt.LiveLoop(blob, scene=scene, margin=0.01, clock=clock)
    policy = hydra_rt.Policy(blob)
    machine = hydra_rt.ModeMachine(checker=hydra_rt.SegmentChecker(scene, margin=0.01))
    control_time = 0.0
    for t in range(12):
        set_all(loop, inputs, t, clock.now)
        live = loop.tick()
        assert live["hold"] == "none" and live["tick"] == t, live["hold_detail"]
        out = policy.step({k: v[t] for k, v in inputs.items()})
        pose = np.concatenate([inputs["ee_position"][t], inputs["ee_orientation"][t]])
        want = machine.tick(out, pose, control_time)
        control_time += 0.1
        assert live["source"] == want["source"]
        assert live["action"].tobytes() == want["action"].tobytes()
        assert live["output"].action.tobytes() == out.action.tobytes()
        clock.now += 0.1
    assert loop.counters["ticks"] == 12 and loop.counters["none"] == 12


def test_each_hold_reason(blob_and_inputs):
    blob, inputs = blob_and_inputs
    clock = ScriptClock()
    loop = hydra_rt.LiveLoop(blob, clock=clock)
    r = loop.tick()
    assert (r["hold"], r["hold_detail"]) == ("stale", "input 'image': nothing received yet")
    assert r["source"] == "hold" and r["output"] is None

    set_all(loop, inputs, 0, clock.now)
    sent = loop.tick()
    assert sent["hold"] == "none"

    set_all(loop, inputs, 1, clock.now - 0.3)
    r = loop.tick()
    assert r["hold"] == "stale" and "is 0.3 s old" in r["hold_detail"]
    # a hold: zero delta, the last command's gripper
    assert r["action"][:6].tolist() == [0.0] * 6 and r["action"][6] == sent["action"][6]

    set_all(loop, inputs, 1, clock.now)
    loop.set("gripper_pos", inputs["gripper_pos"][1], clock.now - 0.12)
    r = loop.tick()
    assert r["hold"] == "skewed" and "'gripper_pos' and 'image' are 0.12 s apart" in r["hold_detail"]

    set_all(loop, inputs, 1, clock.now)
    clock.per_read = 0.5
    r = loop.tick()
    clock.per_read = 0.0
    assert r["hold"] == "deadline_missed" and r["elapsed_s"] == pytest.approx(0.5)
    assert loop.policy_tick == 1  # the step was undone

    clock.now += 1.0
    set_all(loop, inputs, 1, clock.now)
    loop.set("ee_position", np.float32([0, np.nan, 0]), clock.now)
    r = loop.tick()
    assert r["hold"] == "invalid_input"
    assert r["hold_detail"] == "end-effector pose: position is not finite (nan)"
    with pytest.raises(ValueError, match="input 'gripper_pos': got 2 values, the policy expects 1"):
        loop.set("gripper_pos", np.float32([0, 0]), clock.now)
    assert loop.tick()["hold"] == "invalid_input"
    with pytest.raises(ValueError, match="no input 'nope'"):
        loop.set("nope", np.float32([0]), clock.now)

    def broken():
        raise RuntimeError("no time")
    r = hydra_rt.LiveLoop(blob, clock=broken).tick()
    assert (r["hold"], r["hold_detail"]) == ("invalid_input", "the clock read nan")
    assert loop.counters == {"ticks": 7, "none": 1, "stale": 2, "skewed": 1,
                             "deadline_missed": 1, "invalid_input": 2, "unsafe": 0}
    loop.reset()
    assert loop.counters["ticks"] == 0 and loop.policy_tick == 0


def test_bad_options_raise(blob_and_inputs):
    blob, _ = blob_and_inputs
    with pytest.raises(ValueError, match="max_skew_s must be finite and > 0"):
        hydra_rt.LiveLoop(blob, max_skew_s=0.0)
    with pytest.raises(ValueError, match="controller: expected 'real_robot', 'sim' or a dict, got 'fast'"):
        hydra_rt.LiveLoop(blob, controller="fast")
