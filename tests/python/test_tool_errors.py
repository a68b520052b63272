"""The Python tools end bad input with one line naming the problem and exit 2,
not a traceback."""
import os
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(*args):
    return subprocess.run([sys.executable, *map(str, args)], cwd=REPO, capture_output=True,
                          text=True, timeout=300)


@pytest.mark.parametrize("args,message", [
    (["-m", "exporter.export", "--preset", "nope", "--out", "{tmp}/m.hblob"],
     "export: unknown preset 'nope' (one of authors_84, "),
    (["-m", "exporter.export", "--preset", "low_dim", "--observations", "{tmp}/none.npz",
      "--reference", "{tmp}/m.href", "--out", "{tmp}/m.hblob"],
     "export: {tmp}/none.npz: No such file or directory"),
    (["-m", "exporter.export", "--config", "{tmp}/none.json", "--out", "{tmp}/m.hblob"],
     "export: {tmp}/none.json: No such file or directory"),
    (["-m", "exporter.gate", "{tmp}/none.hblob", "--observations", "{tmp}/none.npz"],
     "gate: {tmp}/none.hblob: No such file or directory"),
    (["-m", "models.train", "--data", "{tmp}/none.hdf5", "--preset", "low_dim", "--out", "{tmp}/r"],
     "train: {tmp}/none.hdf5: No such file or directory"),
    (["-m", "models.train", "--data", "{tmp}/none", "--preset", "low_dim", "--out", "{tmp}/r"],
     "train: {tmp}/none: No such file or directory"),
    (["-m", "models.train", "--data", "{tmp}/none.hdf5", "--preset", "nope", "--out", "{tmp}/r"],
     "train: unknown preset 'nope'"),
    (["bench/compare.py", "{tmp}/none.hblob", "{tmp}/none.href"],
     "compare: {tmp}/none.hblob: MODEL not found")])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, message):
    r = run(*(a.format(tmp=tmp_path) for a in args))
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith(message.format(tmp=tmp_path)), r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_export_gate_on_a_missing_episode(tmp_path):
    r = run("-m", "exporter.export", "--preset", "low_dim", "--out", tmp_path / "m.hblob")
    assert r.returncode == 0, r.stderr
    r = run("-m", "exporter.gate", tmp_path / "m.hblob", "--observations", tmp_path / "ep.npz")
    assert r.returncode == 2 and r.stderr == f"gate: {tmp_path}/ep.npz: No such file or directory\n"


def test_train_help_offers_models_torchrun_not_plain_torchrun():
    r = run("-m", "models.train", "--help")
    assert r.returncode == 0
    assert "-m models.torchrun " in r.stdout
    assert not any(line.lstrip().startswith("torchrun") for line in r.stdout.splitlines())

