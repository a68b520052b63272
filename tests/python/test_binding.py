"""The hydra_rt Python module (python/hydra_rt_module.cc) against the PyTorch
reference policy, the hydra-rt CLI and the mode machine's documented ticks.

The module is imported from $HYDRA_BUILD_DIR/python (default build/python);
the tests skip when it was not built (no pybind11-dev or python3-dev)."""
import glob
import json
import os
import sys

import numpy as np
import pytest
import torch

from exporter.export import export_policy
from exporter.reference import random_inputs, record
from hydra_cli import hydra_rt as hydra_rt_cli, needs_hydra_rt
from models.config import ModelConfig
from models.policy import random_policy

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODULE_DIR = os.path.join(os.environ.get("HYDRA_BUILD_DIR", os.path.join(REPO, "build")), "python")
if not glob.glob(os.path.join(MODULE_DIR, "hydra_rt*.so")):
    pytest.skip(f"the hydra_rt module is not built in {MODULE_DIR} "
                "(needs pybind11-dev and python3-dev)", allow_module_level=True)
sys.path.insert(0, MODULE_DIR)
import hydra_rt  # noqa: E402

torch.set_num_threads(1)
TICKS = 13
SCENE = os.path.join(REPO, "tests/c/wall_scene.json")
IDENTITY = [0, 0, 0, 1]


def exported(tmp_path, fixture, ticks=TICKS):
    """(torch policy, blob path, {input: [T, ...]}) for a tests/fixtures config."""
    cfg = ModelConfig.from_json(open(os.path.join(REPO, f"tests/fixtures/{fixture}.json")).read())
    policy = random_policy(cfg, seed=3)
    blob = tmp_path / f"{fixture}.hblob"
    export_policy(policy, blob)
    return policy, blob, random_inputs(cfg, ticks, seed=4)


def run_binding(policy, inputs):
    """{output: [T, ...]} from stepping the binding over every tick."""
    ticks = len(next(iter(inputs.values())))
    rows = [policy.step({k: v[t] for k, v in inputs.items()}).as_dict() for t in range(ticks)]
    return {k: np.stack([r[k] for r in rows]) for k in rows[0]}


@pytest.fixture(scope="module")
def two_camera(tmp_path_factory):
    return exported(tmp_path_factory.mktemp("two_camera"), "small_two_camera")


def test_inputs_and_config_summary(two_camera):
    _, blob, _ = two_camera
    policy = hydra_rt.Policy(str(blob))
    assert [(s.name, s.kind, s.shape) for s in policy.inputs] == [
        ("image", "image", (48, 64, 3)), ("ego_image", "image", (48, 64, 3)),
        ("ee_position", "low_dim", (3,)), ("ee_orientation", "low_dim", (4,)),
        ("gripper_pos", "low_dim", (1,))]
    c = policy.config
    assert (c["action_dim"], c["action_head"], c["waypoint_dim"], c["reset_every"]) == (
        7, "deterministic", 8, 10)
    assert c["has_mode_head"] and c["has_sparse_head"] and c["arena_bytes"] > 0


@pytest.mark.parametrize("fixture,keys", [
    ("small_two_camera", ["action", "mode_logits", "waypoint"]),
    ("small_gmm", ["action", "gmm_means", "gmm_logits"])])
def test_outputs_match_the_pytorch_reference(tmp_path, fixture, keys):
    torch_policy, blob, inputs = exported(tmp_path, fixture)
    got = run_binding(hydra_rt.Policy(str(blob)), inputs)
    want = record(torch_policy, inputs)
    assert sorted(got) == sorted(keys)
    for k in keys:
        assert got[k].dtype == np.float32
        np.testing.assert_allclose(got[k], want[k].reshape(got[k].shape), atol=1e-4, err_msg=k)
    if "mode_logits" in got:
        np.testing.assert_array_equal(got["mode_logits"].argmax(-1),
                                      want["mode_logits"].argmax(-1))


@needs_hydra_rt
@pytest.mark.parametrize("fixture", ["small_two_camera", "small_gmm"])
def test_outputs_equal_hydra_rt_run_bitwise(tmp_path, fixture):
    _, blob, inputs = exported(tmp_path, fixture)
    np.savez(tmp_path / "ep.npz", **{"obs/" + k: v for k, v in inputs.items()})
    r = hydra_rt_cli("run", blob, "--observations", tmp_path / "ep.npz",
                     "--out", tmp_path / "out.npz")
    assert r.returncode == 0, r.stderr
    got = run_binding(hydra_rt.Policy(str(blob)), inputs)
    with np.load(tmp_path / "out.npz") as cli:
        assert sorted(cli.files) == sorted(got)
        for k in cli.files:
            np.testing.assert_array_equal(got[k], cli[k], err_msg=k)


def test_other_layouts_are_converted_to_the_same_outputs(two_camera):
    """A crop of a wider frame (packed pixels, longer rows) is read in place; a
    mirrored frame, float64 and list low-dim inputs are converted once: every
    layout gives the outputs of the plain C-contiguous float32 arrays."""
    _, blob, inputs = two_camera
    plain = {k: v[0] for k, v in inputs.items()}
    wide = np.zeros((48, 80, 3), np.uint8)
    wide[:, 8:72] = plain["image"]
    mirrored = np.ascontiguousarray(plain["ego_image"][:, ::-1])[:, ::-1]
    assert not mirrored.flags["C_CONTIGUOUS"]
    other = {"image": wide[:, 8:72], "ego_image": mirrored,
             "ee_position": plain["ee_position"].astype(np.float64),
             "ee_orientation": plain["ee_orientation"].tolist(),
             "gripper_pos": plain["gripper_pos"]}
    policy = hydra_rt.Policy(str(blob))
    want = policy.step(plain).as_dict()
    policy.reset()
    got = policy.step(other).as_dict()
    for k in want:
        np.testing.assert_array_equal(got[k], want[k], err_msg=k)


def test_reset_tick_and_from_bytes(two_camera):
    _, blob, inputs = two_camera
    first = {k: v[0] for k, v in inputs.items()}
    policy = hydra_rt.Policy(str(blob))
    want = policy.step(first).as_dict()
    policy.step({k: v[1] for k, v in inputs.items()})
    assert policy.tick == 2
    policy.reset()
    assert policy.tick == 0
    again = policy.step(first).as_dict()
    from_bytes = hydra_rt.Policy.from_bytes(blob.read_bytes()).step(first).as_dict()
    for k in want:
        np.testing.assert_array_equal(again[k], want[k], err_msg=k)
        np.testing.assert_array_equal(from_bytes[k], want[k], err_msg=k)


def test_input_errors_raise_naming_the_input(two_camera):
    _, blob, inputs = two_camera
    policy = hydra_rt.Policy(str(blob))
    good = {k: v[0] for k, v in inputs.items()}

    def fails(change, message, error=ValueError):
        bad = {**good, **change}
        for k in [k for k, v in change.items() if v is None]:
            del bad[k]
        with pytest.raises(error) as e:
            policy.step(bad)
        assert message in str(e.value)

    fails({"gripper_pos": None}, "input 'gripper_pos' (low-dim) is missing")
    fails({"eef_pos": good["ee_position"]},
          "no input 'eef_pos'; the policy reads: image, ego_image, ee_position")
    fails({"image": good["image"][:, :60]}, "'image'")
    fails({"image": good["image"].astype(np.float32)}, "input 'image': expected a uint8 frame")
    fails({"image": good["image"][..., 0]}, "input 'image': expected shape (height, width, 3)")
    fails({"ee_position": good["ee_position"][None]},
          "input 'ee_position': expected shape (3,), got (1, 3)")
    fails({"ee_position": good["ee_position"][:2]}, "'ee_position'")
    fails({"ee_position": np.array([0.1, np.nan, 0.2], np.float32)},
          "low-dim input 'ee_position'[1] is NaN")
    assert policy.tick == 0  # no failed step advanced the policy
    policy.step(good)
    assert policy.tick == 1


def test_load_errors():
    with pytest.raises(hydra_rt.Error, match="cannot open /nonexistent/m.hblob"):
        hydra_rt.Policy("/nonexistent/m.hblob")
    with pytest.raises(hydra_rt.Error, match="shorter than the 128-byte header"):
        hydra_rt.Policy.from_bytes(b"\0" * 100)
    assert issubclass(hydra_rt.Error, RuntimeError)


def output(mode, waypoint, motion=(0,) * 6, gripper=0.5):
    """A 7-d policy output with mode logits +-2 (as tests/cpp/control do)."""
    return hydra_rt.PolicyOutput(action=[*motion, gripper],
                                 mode_logits=[2, -2] if mode == 0 else [-2, 2],
                                 waypoint=[*waypoint, *IDENTITY])


def test_policy_output_views_and_mode():
    out = output(0, [0.1, 0.2, 0.3])
    assert out.mode == 0 and out.gmm_means is None
    np.testing.assert_array_equal(out.waypoint, np.float32([0.1, 0.2, 0.3, 0, 0, 0, 1]))
    out.mode_logits[:] = [0, 1]  # a view: writing changes the output
    assert out.mode == 1
    assert hydra_rt.PolicyOutput(action=np.zeros(7)).mode == 1  # no mode head: dense
    with pytest.raises(ValueError, match="mode_logits: expected 2 numbers"):
        hydra_rt.PolicyOutput(action=np.zeros(7), mode_logits=[1.0])


def follow(machine, outputs, pose, dt=0.1):
    """Ticks `machine` at 10 Hz; the arm executes each command's translation."""
    results, t = [], 0.0
    pose = np.array(pose, np.float64)
    for out in outputs:
        r = machine.tick(out, pose, t)
        pose[:3] += r["action"][:3]
        results.append(r)
        t += dt
    return results


def test_mode_machine_latches_follows_and_releases_when_reached():
    machine = hydra_rt.ModeMachine()
    dense = output(1, [1, 1, 1], motion=(0.01, 0, 0, 0, 0, 0))
    sparse = output(0, [0.07, 0, 0.3])
    r = follow(machine, [dense, sparse, dense, sparse, dense, sparse], [0, 0, 0.3, *IDENTITY])
    assert [x["source"] for x in r] == ["dense", "waypoint", "waypoint", "waypoint", "dense",
                                        "waypoint"]
    assert [x["segment_ticks"] for x in r] == [0, 1, 2, 3, 4, 1]
    assert [x["release"] for x in r] == ["none"] * 4 + ["reached", "none"]
    assert r[0]["action"].tolist() == pytest.approx([0.01, 0, 0, 0, 0, 0, 0.5])
    assert r[1]["latched_now"] and r[1]["action"][0] == pytest.approx(0.025)
    assert r[2]["mode"] == 1 and r[2]["latched"]  # dense ignored while latched
    assert r[3]["action"][0] == pytest.approx(0.01)
    assert r[4]["segment_seconds"] == pytest.approx(0.3)
    assert r[5]["latched_now"]  # a new latch no earlier than the tick after the release


def test_mode_machine_timeout_releases_on_segment_tick_51_at_10hz_and_5s():
    machine = hydra_rt.ModeMachine()
    still = [0, 0, 0.3, *IDENTITY]
    far = output(0, [10, 0, 0.3])
    r = [machine.tick(far, still, 3.0 + 0.1 * i) for i in range(51)]
    assert [x["source"] for x in r] == ["waypoint"] * 50 + ["dense"]
    assert [x["release"] for x in r] == ["none"] * 50 + ["timeout"]
    assert r[-1]["segment_ticks"] == 51 and r[-1]["segment_seconds"] == pytest.approx(5.0)
    assert not machine.latched


def test_mode_machine_rejects_a_waypoint_behind_the_wall_and_bad_input():
    checker = hydra_rt.SegmentChecker(hydra_rt.Scene.load(SCENE))
    machine = hydra_rt.ModeMachine(checker=checker)
    pose = [0, 0, 0.3, *IDENTITY]
    r = machine.tick(output(0, [0.9, 0, 0.3]), pose, 0.0)
    assert (r["source"], r["rejection"], r["latched"]) == ("dense", "collision", False)
    assert r["check"]["obstacle"] == "wall" and 0 < r["check"]["time_of_contact"] < 1
    assert machine.tick(output(0, [0.3, 0, 0.3]), pose, 0.1)["latched_now"]
    with pytest.raises(ValueError, match="current"):
        machine.tick(output(0, [0.3, 0, 0.3]), [np.nan, 0, 0.3, *IDENTITY], 0.2)
    assert not machine.latched  # released (kInvalidInput): the robot holds
    with pytest.raises(ValueError, match="current: expected 7 numbers"):
        machine.tick(output(1, [0, 0, 0]), [0, 0, 0.3], 0.3)
    with pytest.raises(ValueError, match="timeout_s must be finite and > 0"):
        hydra_rt.ModeMachine(timeout_s=0)
    with pytest.raises(ValueError, match="controller: expected 'real_robot', 'sim' or a dict"):
        hydra_rt.ModeMachine(controller="ur5")


def test_segment_check_on_a_simple_scene():
    scene = hydra_rt.Scene.load(SCENE)
    assert scene.obstacles == ["table", "wall"] and scene.gripper == ["cube"]
    assert scene.workspace == ([-1, -1, 0], [1, 1, 0.6])
    checker = hydra_rt.SegmentChecker(scene)
    start = [0, 0, 0.3, *IDENTITY]
    hit = checker.check(start, [0.9, 0, 0.3, *IDENTITY])
    # The cube's face (half side 1 cm) meets the wall's (x = 0.495) at x = 0.485.
    assert (hit["verdict"], hit["safe"], hit["obstacle"]) == ("collision", False, "wall")
    assert hit["time_of_contact"] == pytest.approx(0.485 / 0.9, abs=1e-3)
    free = checker.check(start, [0.3, 0.2, 0.3, *IDENTITY])
    assert free == {"verdict": "free", "safe": True, "piece": 0, "time_of_contact": 1.0,
                    "obstacle": None}
    assert checker.check(start, [0, 0, 0.9, *IDENTITY])["verdict"] == "outside_workspace"
    # A margin of 2 cm makes the cube touch the wall 2 cm earlier.
    inflated = hydra_rt.SegmentChecker(scene, margin=0.02).check(start, [0.9, 0, 0.3, *IDENTITY])
    assert inflated["time_of_contact"] == pytest.approx(0.465 / 0.9, abs=1e-3)
    with pytest.raises(ValueError, match="not finite"):
        checker.check(start, [0, np.inf, 0.3, *IDENTITY])


def test_scene_errors_name_the_problem():
    text = json.loads(open(SCENE).read())
    text["obstacles"][1]["shape"] = "blob"
    with pytest.raises(ValueError, match="blob"):
        hydra_rt.Scene.parse(json.dumps(text))
    with pytest.raises(hydra_rt.Error, match="/nonexistent/scene.json"):
        hydra_rt.Scene.load("/nonexistent/scene.json")
