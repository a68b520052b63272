"""Reference recorded from a user's observations npz (obs/<key> arrays)."""
import numpy as np
import pytest
import torch

from exporter.blob_format import read_blob
from exporter.export import main as export_main
from exporter.observations import load_observations
from hydra_cli import hydra_rt, needs_hydra_rt
from models.config import ModelConfig

torch.set_num_threads(1)


def episode(cfg, ticks, seed=0):
    rng = np.random.default_rng(seed)
    obs = {f"obs/{c.name}": rng.integers(0, 256, (ticks, c.height, c.width, 3), dtype=np.uint8)
           for c in cfg.cameras}
    obs.update({f"obs/{d.name}": rng.normal(size=(ticks, d.dim)) for d in cfg.low_dim})  # float64
    return obs


@needs_hydra_rt
def test_reference_replays_the_given_episode(tmp_path, capsys):
    cfg = ModelConfig.preset("authors_84")
    obs = episode(cfg, 13)
    obs["obs/ee_orientation_eul"] = np.zeros((13, 3))  # extra arrays are ignored
    np.savez(tmp_path / "ep.npz", **obs)
    blob, ref = tmp_path / "m.hblob", tmp_path / "m.href"
    assert export_main(["--preset", "authors_84", "--out", str(blob), "--reference", str(ref),
                        "--observations", str(tmp_path / "ep.npz")]) == 0
    assert "13 ticks from observations" in capsys.readouterr().out
    meta, tensors = read_blob(ref)
    assert meta["resets"] == [0, 10] and meta["ticks"] == 13
    assert meta["source"] == f"observations {tmp_path / 'ep.npz'}"
    for c in cfg.cameras:
        np.testing.assert_array_equal(tensors["obs." + c.name], obs["obs/" + c.name])
    np.testing.assert_array_equal(tensors["obs.ee_position"],
                                  obs["obs/ee_position"].astype(np.float32))
    r = hydra_rt("check", blob, ref)
    assert r.returncode == 0 and "13 ticks: PASS" in r.stdout, r.stdout + r.stderr


def test_every_missing_or_misshaped_array_is_named(tmp_path):
    cfg = ModelConfig.preset("authors_84")
    obs = episode(cfg, 4)
    del obs["obs/gripper_pos"]
    obs["obs/image"] = obs["obs/image"][:, :80]
    obs["obs/ee_position"] = obs["obs/ee_position"][:3]
    np.savez(tmp_path / "ep.npz", **obs)
    with pytest.raises(ValueError) as e:
        load_observations(tmp_path / "ep.npz", cfg)
    msg = str(e.value)
    assert "obs/image is uint8 [4, 80, 84, 3], expected uint8 [T, 84, 84, 3]" in msg
    assert "missing obs/gripper_pos (float [T, 1])" in msg
    assert "disagree on the number of ticks: [3, 4]" in msg


def test_export_cli_exits_2_with_the_message(tmp_path, capsys):
    np.savez(tmp_path / "ep.npz", **{"obs/ee_position": np.zeros((2, 3))})
    assert export_main(["--preset", "low_dim", "--out", str(tmp_path / "m.hblob"),
                        "--reference", str(tmp_path / "m.href"),
                        "--observations", str(tmp_path / "ep.npz")]) == 2
    assert "missing obs/object (float [T, 14])" in capsys.readouterr().err
