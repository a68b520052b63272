"""hydra-rt run: per-tick outputs of a recorded episode, as an npz, and its
mode-machine replay as JSON lines (--events)."""
import json

import numpy as np
import pytest
import torch

from exporter.export import export_policy
from exporter.reference import random_inputs, record
from hydra_cli import hydra_rt, needs_hydra_rt
from models.config import ModelConfig
from models.policy import random_policy

torch.set_num_threads(1)
pytestmark = needs_hydra_rt


def exported(tmp_path, fixture, ticks=13):
    cfg = ModelConfig.from_json(open(f"tests/fixtures/{fixture}.json").read())
    policy = random_policy(cfg, seed=3)
    export_policy(policy, tmp_path / "m.hblob")
    inputs = random_inputs(cfg, ticks, seed=4)
    return policy, inputs


@pytest.mark.parametrize("fixture,outputs", [
    ("small_gmm", {"action": (13, 7), "gmm_means": (13, 5, 7), "gmm_logits": (13, 5)}),
    ("small_two_camera", {"action": (13, 7), "mode_logits": (13, 2), "waypoint": (13, 8)})])
def test_run_writes_every_output_per_tick(tmp_path, fixture, outputs):
    policy, inputs = exported(tmp_path, fixture)
    obs = {"obs/" + k: v if v.dtype == np.uint8 else v.astype(np.float64)  # f8 is accepted
           for k, v in inputs.items()}
    np.savez(tmp_path / "ep.npz", **obs)
    r = hydra_rt("run", tmp_path / "m.hblob", "--observations", tmp_path / "ep.npz",
                 "--out", tmp_path / "out.npz")
    assert r.returncode == 0, r.stderr
    assert "13 ticks" in r.stdout and "reset every 10 ticks" in r.stdout
    want = record(policy, inputs)
    with np.load(tmp_path / "out.npz") as got:
        assert {k: got[k].shape for k in got.files} == outputs
        for k in outputs:
            assert got[k].dtype == np.float32
            np.testing.assert_allclose(got[k], want[k].reshape(outputs[k]), atol=1e-4, err_msg=k)
        if "gmm_logits" in outputs:
            np.testing.assert_array_equal(got["gmm_logits"].argmax(-1),
                                          want["gmm_logits"].argmax(-1))
        if "mode_logits" in outputs:
            np.testing.assert_array_equal(got["mode_logits"].argmax(-1),
                                          want["mode_logits"].argmax(-1))


def test_missing_and_misshaped_arrays_exit_2_naming_each(tmp_path):
    _, inputs = exported(tmp_path, "small_two_camera", ticks=3)
    obs = {"obs/" + k: v for k, v in inputs.items()}
    del obs["obs/gripper_pos"]
    obs["obs/image"] = obs["obs/image"][:, :, :60]
    np.savez(tmp_path / "ep.npz", **obs)
    r = hydra_rt("run", tmp_path / "m.hblob", "--observations", tmp_path / "ep.npz",
                 "--out", tmp_path / "out.npz")
    assert r.returncode == 2
    assert "obs/image is u1 [3, 48, 60, 3], expected u1 [T, 48, 64, 3]" in r.stderr
    assert "missing obs/gripper_pos (f4 or f8 [T, 1])" in r.stderr
    assert not (tmp_path / "out.npz").exists()


def test_compressed_npz_is_refused_with_the_fix(tmp_path):
    _, inputs = exported(tmp_path, "small_gmm", ticks=2)
    np.savez_compressed(tmp_path / "ep.npz", **{"obs/" + k: v for k, v in inputs.items()})
    r = hydra_rt("run", tmp_path / "m.hblob", "--observations", tmp_path / "ep.npz",
                 "--out", tmp_path / "out.npz")
    assert r.returncode == 2
    assert "compressed (np.savez_compressed); write the file with np.savez" in r.stderr


def test_truncated_npz_is_refused(tmp_path):
    _, inputs = exported(tmp_path, "small_gmm", ticks=2)
    np.savez(tmp_path / "ep.npz", **{"obs/" + k: v for k, v in inputs.items()})
    data = (tmp_path / "ep.npz").read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[:len(data) // 2])
    r = hydra_rt("run", tmp_path / "m.hblob", "--observations", tmp_path / "cut.npz",
                 "--out", tmp_path / "out.npz")
    assert r.returncode == 2 and "not a valid .npz" in r.stderr, r.stderr


def replay(tmp_path, *extra):
    """`run --events` over the replay fixture: (result, events, blob, episode, scene)."""
    import replay_fixture
    blob, ep, scene = replay_fixture.write(tmp_path)
    r = hydra_rt("run", blob, "--observations", ep, "--scene", scene,
                 "--events", tmp_path / "ev.jsonl", "--timeout", 0.5, *extra)
    events = [json.loads(line) for line in open(tmp_path / "ev.jsonl")] if r.returncode == 0 else []
    return r, events, blob, ep, scene


def test_dataset_keys_outside_obs_are_ignored(tmp_path):
    r, _, blob, ep, _ = replay(tmp_path)
    with np.load(ep) as f:
        assert f["done"].dtype == np.bool_  # |b1, which the npz reader does not read
    r = hydra_rt("run", blob, "--observations", ep, "--out", tmp_path / "out.npz")
    assert r.returncode == 0, r.stderr
    with np.load(tmp_path / "out.npz") as got:
        assert got["action"].shape == (40, 7)


def test_events_replay_the_mode_machine_consistently(tmp_path):
    r, events, *_ = replay(tmp_path, "--out", tmp_path / "out.npz")
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout and "40 tick events" in r.stdout
    assert (tmp_path / "out.npz").exists()
    assert [e["tick"] for e in events] == list(range(40))
    latched = False
    for e in events:
        assert set(e) == {"tick", "policy_mode", "executed", "latched", "latched_now", "shortened",
                          "waypoint", "release", "rejection", "detail", "segment_ticks",
                          "segment_seconds", "command", "eef"}
        if e["release"]:
            assert latched and not e["latched"] and e["waypoint"] is not None, e
        if e["latched_now"]:
            assert not latched and e["segment_ticks"] == 1 and e["segment_seconds"] == 0
        if e["latched"] and not e["latched_now"]:
            assert e["segment_ticks"] == prev["segment_ticks"] + 1
            assert e["segment_seconds"] == pytest.approx(prev["segment_seconds"] + 0.1)
            assert e["waypoint"] == prev["waypoint"]
        if e["rejection"]:
            assert not e["latched"] and e["rejection"]["obstacle"] == "wall", e
        assert e["executed"] == ("waypoint" if e["latched"] else "dense")
        assert len(e["command"]) == 7
        latched, prev = e["latched"], e
    rejected = [e["tick"] for e in events if e["rejection"]]
    releases = [(e["tick"], e["release"]) for e in events if e["release"]]
    # The path to W crosses the wall until the end effector passes y ≈ -0.14 (tick 13).
    assert rejected == list(range(13))
    assert releases == [(18, "timeout"), (24, "timeout"), (30, "timeout"), (36, "timeout"),
                        (39, "reached")]
    with np.load(tmp_path / "episode.npz") as ep:
        np.testing.assert_allclose([e["eef"]["position"] for e in events], ep["obs/ee_position"])
    np.testing.assert_allclose(events[13]["waypoint"]["position"], [0.5, 0, 0.3], atol=1e-3)


def test_events_without_a_scene_never_reject(tmp_path):
    import replay_fixture
    blob, ep, _ = replay_fixture.write(tmp_path)
    r = hydra_rt("run", blob, "--observations", ep, "--events", tmp_path / "ev.jsonl")
    assert r.returncode == 0 and "no scene" in r.stdout, r.stderr
    events = [json.loads(line) for line in open(tmp_path / "ev.jsonl")]
    assert events[0]["latched_now"] and not any(e["rejection"] for e in events)


def test_events_need_the_end_effector_pose(tmp_path):
    _, inputs = exported(tmp_path, "small_gmm", ticks=2)
    np.savez(tmp_path / "ep.npz", **{"obs/" + k: v for k, v in inputs.items()})
    r = hydra_rt("run", tmp_path / "m.hblob", "--observations", tmp_path / "ep.npz",
                 "--events", tmp_path / "ev.jsonl")
    assert r.returncode == 2
    assert r.stderr == ("run: --events needs the end-effector pose, but the policy has no pose "
                        "inputs (ee_position[3] + ee_orientation[4] or robot0_eef_pos[3] + "
                        "robot0_eef_quat[4])\n")
