"""A checkpoint cannot run code: every entry point that reads a .pt/.pth
(export --checkpoint, --from robomimic, --from muse, train --resume) refuses
a pickle that names a callable outside the weights allow-list, in the zip and
the legacy format, unless --trust-checkpoint is given; damaged files give a
one-line error and exit 2."""
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from models.checkpoint import CheckpointError, read_checkpoint, save_policy_checkpoint
from models.config import ModelConfig
from models.policy import random_policy
from models.synthetic_demos import make_demos, task_config
from models.train import TrainOptions, train
from synthetic_checkpoints import muse_checkpoint, muse_facts, robomimic_checkpoint

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class CreatesFile:
    """Unpickling this calls open(path, 'w'): the file appearing means code ran."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


FORMATS = {"zip": True, "legacy": False}


def save(obj, path, fmt):
    torch.save(obj, path, _use_new_zipfile_serialization=FORMATS[fmt])


def export(*args):
    return subprocess.run([sys.executable, "-m", "exporter.export", *map(str, args)],
                          capture_output=True, text=True, cwd=REPO)


def evil_sources(tmp_path, fmt, marker):
    """(export arguments, checkpoint path) per entry point, each checkpoint
    a real one of its family with the payload added."""
    payload = CreatesFile(marker)
    own = tmp_path / "own.pt"
    policy = random_policy(ModelConfig.preset("low_dim"), seed=0)
    save({"config": policy.cfg.to_dict(), "state_dict": policy.state_dict(), "note": payload},
         own, fmt)
    rm = tmp_path / "rm.pth"
    ckpt = robomimic_checkpoint(tmp_path / "rm_clean.pth", gmm=False, seed=1)
    ckpt["variable_state"] = payload
    save(ckpt, rm, fmt)
    muse = tmp_path / "muse.pt"
    state = muse_checkpoint(tmp_path / "muse_clean.pt", native=(48, 64), crop=(40, 56), seed=2)
    save({"step": 1, "model": state, "extra": payload}, muse, fmt)
    facts = tmp_path / "facts.json"
    muse_facts(facts, native=(48, 64), crop=(40, 56))
    return {"checkpoint": (["--checkpoint", own], own),
            "robomimic": (["--from", "robomimic", rm], rm),
            "muse": (["--from", "muse", muse, "--facts", facts], muse)}


@pytest.mark.parametrize("fmt", sorted(FORMATS))
def test_every_export_entry_point_refuses_a_payload(tmp_path, fmt):
    marker = tmp_path / "pwned"
    for name, (args, path) in evil_sources(tmp_path, fmt, marker).items():
        r = export(*args, "--out", tmp_path / f"{name}.hblob")
        assert r.returncode == 2, (name, r.stdout, r.stderr)
        assert not marker.exists(), f"{name}: the payload ran"
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1, (name, r.stderr)
        assert "builtins.open" in lines[0] or "io.open" in lines[0], lines[0]
        assert "--trust-checkpoint" in lines[0] and str(path) in lines[0], lines[0]
        assert not (tmp_path / f"{name}.hblob").exists()


def test_trust_flag_really_unpickles_everything(tmp_path):
    """The flag is the only way past the allow-list, and it does what it says."""
    marker = tmp_path / "pwned"
    args, _ = evil_sources(tmp_path, "zip", marker)["checkpoint"]
    r = export(*args, "--trust-checkpoint", "--out", tmp_path / "m.hblob")
    assert r.returncode == 0, r.stderr
    assert marker.exists()


@pytest.mark.parametrize("fmt", sorted(FORMATS))
def test_train_resume_refuses_a_payload(tmp_path, fmt):
    cfg = task_config(hidden=16)
    marker = tmp_path / "pwned"
    ckpt = tmp_path / "resume.pt"
    policy = random_policy(cfg, seed=0)
    save({"config": cfg.to_dict(), "state_dict": policy.state_dict(), "optimizer": {},
          "step": 1, "options": CreatesFile(marker)}, ckpt, fmt)
    opts = TrainOptions(steps=2, batch_size=2, resume=str(ckpt), log_every=10 ** 9,
                        out_dir=str(tmp_path / "run"), export=False)
    with pytest.raises(CheckpointError, match="builtins.open|io.open"):
        train(cfg, make_demos(2, seed=0), opts)
    assert not marker.exists()


def test_what_real_checkpoints_hold_loads(tmp_path):
    """Tensors (any dtype), OrderedDicts, numpy arrays, nested plain values
    pass unchanged in both formats; a numpy object array is refused by name."""
    policy = random_policy(ModelConfig.preset("low_dim"), seed=0)
    for fmt in FORMATS:
        path = tmp_path / f"{fmt}.pt"
        meta = {"epoch": 3, "shapes": {"obs": [3, 84, 84]}, "name": "Lift", "ok": True,
                "bf": torch.ones(2, dtype=torch.bfloat16), "steps": torch.arange(4)}
        save({"state_dict": policy.state_dict(), "meta": meta}, path, fmt)
        got = read_checkpoint(path)
        assert got["meta"]["epoch"] == 3 and got["meta"]["shapes"] == meta["shapes"]
        assert torch.equal(got["meta"]["bf"], meta["bf"])
        for k, v in policy.state_dict().items():
            assert torch.equal(got["state_dict"][k], v), k
        stats = {"mean": np.arange(3, dtype=np.float32), "n": np.int64(4), "std": 0.25}
        save({"stats": stats}, path, fmt)
        got = read_checkpoint(path)["stats"]
        np.testing.assert_array_equal(got["mean"], stats["mean"])
        assert got["n"] == 4 and got["std"] == 0.25
        save({"stats": np.array([CreatesFile(tmp_path / "pwned")], dtype=object)}, path, fmt)
        with pytest.raises(CheckpointError, match="--trust-checkpoint"):
            read_checkpoint(path)
        assert not (tmp_path / "pwned").exists()


def test_damaged_checkpoints_are_one_line_errors(tmp_path):
    policy = random_policy(ModelConfig.preset("low_dim"), seed=0)
    good = tmp_path / "good.pt"
    save_policy_checkpoint(good, policy)
    data = good.read_bytes()
    cases = {"empty.pt": b"", "truncated.pt": data[: len(data) // 2],
             "text.pt": b"not a checkpoint\n", "flipped.pt": data[:40] + b"\xff" * 64 + data[104:]}
    for name, content in cases.items():
        (tmp_path / name).write_bytes(content)
    cases["missing.pt"] = None
    for name in cases:
        r = export("--checkpoint", tmp_path / name, "--out", tmp_path / "m.hblob")
        assert r.returncode == 2, (name, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in r.stderr, (name, r.stderr)
        assert name in lines[0], lines[0]
    wrong = tmp_path / "wrong.pt"
    torch.save({"weights": torch.ones(3)}, wrong)
    r = export("--checkpoint", wrong, "--out", tmp_path / "m.hblob")
    assert r.returncode == 2 and "'config' and 'state_dict'" in r.stderr, r.stderr
