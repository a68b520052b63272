"""hydra-rt run: per-tick outputs of a recorded episode, as an npz."""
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
