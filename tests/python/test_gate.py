"""The accuracy gate (exporter/gate.py) on the sensitive fixtures: --dtype auto
keeps every decision with its safety margin and the bounds, the stored table
describes the blob's bytes, hydra-rt check / inspect print it, and the gate
re-runs on an existing blob; bad input is a one-line error (exit 2)."""
import os
import re

import numpy as np
import pytest
import torch

from exporter import export, gate
from exporter.accuracy import DECOUPLED_SAFETY, SAFETY, failures, measure
from exporter.blob_format import read_blob_tensors
from exporter.provenance import accuracy_of
from exporter.export import export_policy
from exporter.observations import load_observations
from exporter.reference import random_inputs, record
from exporter.runtime_cli import MAX_THREADS, REPO, run_episode
from hydra_cli import hydra_rt, needs_hydra_rt
from models.checkpoint import save_policy_checkpoint
from models.config import ModelConfig
from models.policy import random_policy
from sensitive_fixtures import episode, write_episode

torch.set_num_threads(1)
pytestmark = needs_hydra_rt


@pytest.fixture(autouse=True)
def short_timing(monkeypatch):
    monkeypatch.setattr(gate, "BENCH_MS", 500)


def checkpoint(fx, tmp_path):
    path = tmp_path / "policy.pt"
    save_policy_checkpoint(path, fx.policy)
    return str(path)


@pytest.mark.parametrize("name", ["robomimic_gmm", "authors_real"])
def test_auto_keeps_every_decision_and_stores_its_table(sensitive, tmp_path, capsys, name):
    fx = sensitive(name)
    blob, ref = tmp_path / "auto.hblob", tmp_path / "auto.href"
    assert export.main(["--checkpoint", checkpoint(fx, tmp_path), "--dtype", "auto",
                        "--observations", fx.episode, "--out", str(blob),
                        "--reference", str(ref)]) == 0
    out = capsys.readouterr().out
    print(out)
    _, tensors, meta = read_blob_tensors(blob)
    doc = accuracy_of(meta)
    assert doc["precision"] == gate.blob_precision(tensors)
    table = measure(fx.reference, run_episode(blob, fx.episode))
    assert failures(table) == []
    for k, err in table["max_abs_error"].items():  # the whole episode = the two parts
        parts = doc["max_abs_error"][k], doc["held_out"]["max_abs_error"][k]
        assert err == pytest.approx(max(parts), rel=1e-6), k
    assert table["max_abs_error"]["action"] <= 1e-2
    for d in doc["decisions"].values():  # the search saw the first 20 ticks
        assert d["kept"] == d["ticks"] == 20 and d["smallest_headroom"] >= SAFETY
        assert d["decoupled_headroom"] >= DECOUPLED_SAFETY
    held = doc["held_out"]  # and the pick keeps every decision on the 10 it did not see
    assert held["ticks"] == 10 and held["max_abs_error"]["action"] <= 1e-2
    for d in held["decisions"].values():
        assert d["kept"] == d["ticks"] == 10 and d["smallest_headroom"] >= SAFETY
        assert d["decoupled_headroom"] >= DECOUPLED_SAFETY
    if set(doc["precision"].values()) != {"f32"}:
        assert doc["tick_ms"]["blob"] < doc["tick_ms"]["f32"]
    else:
        assert "gate: fp32:" in out
    assert f"{doc['candidates']} candidate(s) evaluated" in out
    r = hydra_rt("check", blob, ref)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "accuracy table (exporter gate, episode" in r.stdout
    assert "smallest reference margin" in r.stdout and "20/20 ticks" in r.stdout
    assert "held out of the search: 10 ticks of " + fx.name + "_episode.npz:" in r.stdout
    r = hydra_rt("inspect", blob)
    assert r.returncode == 0, r.stderr
    assert "lstm.0.weight_ih" in r.stdout and "kept on 20/20 ticks" in r.stdout
    assert meta["provenance"]["family"] == "hydra"
    assert meta["provenance"]["precision"] == doc["precision"]
    assert "provenance: family hydra" in r.stdout


def test_held_out_episodes_veto_a_pick_that_fails_on_them(sensitive, tmp_path, capsys):
    # Episode seed 7 has GMM margins (1e-3) far below any of the fixture's own.
    fx = sensitive("robomimic_gmm")
    other = tmp_path / "other.npz"
    write_episode(other, episode(fx.policy.cfg, seed=7))
    blob = tmp_path / "auto.hblob"
    assert export.main(["--checkpoint", checkpoint(fx, tmp_path), "--dtype", "auto",
                        "--observations", fx.episode, "--held-out", str(other),
                        "--out", str(blob)]) == 0
    out = capsys.readouterr().out
    print(out)
    assert "(30 ticks searched, 30 held out in " + str(other) in out
    doc = accuracy_of(read_blob_tensors(blob)[2])
    assert doc["ticks"] == 30 and doc["held_out"]["episodes"] == ["other.npz"]
    assert doc["held_out"]["ticks"] == 30
    reference = record(fx.policy, load_observations(str(other), fx.policy.cfg))
    assert failures(measure(reference, run_episode(blob, other))) == []


def test_gate_on_an_existing_blob_and_a_new_episode(sensitive, tmp_path, capsys):
    fx = sensitive("robomimic_gmm")
    ckpt = checkpoint(fx, tmp_path)
    blob = tmp_path / "int8.hblob"
    export_policy(fx.policy, blob, precision="conv=int8,linear=int8")
    new_episode = tmp_path / "new_episode.npz"
    write_episode(new_episode, episode(fx.policy.cfg, seed=7))
    rc = gate.main([str(blob), "--observations", str(new_episode), "--float", ckpt, "--write",
                    "--threads", "2"])
    out = capsys.readouterr().out
    _, tensors, meta = read_blob_tensors(blob)
    doc = accuracy_of(meta)
    assert rc == 1 and "gate: FAIL" in out, out
    assert doc["episode"] == "new_episode.npz" and doc["precision"]["layer2"] == "int8"
    assert meta["provenance"]["family"] == "python"  # --write kept what export wrote
    assert doc["tick_ms"]["threads"] == 2 and "hydra-rt bench on 2 thread(s)" in out
    assert doc["decisions"]["gmm_component"]["kept"] < 30 or \
        doc["max_abs_error"]["action"] > 1e-2
    r = hydra_rt("inspect", blob)
    assert "episode new_episode.npz" in r.stdout and "measured at export, 2 threads" in r.stdout
    assert gate.main([str(blob), "--observations", str(new_episode)]) == 2
    assert "holds reduced-precision weights; pass --float" in capsys.readouterr().err


@pytest.fixture
def low_dim(tmp_path):
    cfg = ModelConfig.preset("low_dim")
    policy = random_policy(cfg, seed=1)
    ckpt, ep = tmp_path / "p.pt", tmp_path / "ep.npz"
    save_policy_checkpoint(ckpt, policy)
    np.savez(ep, **{"obs/" + k: v for k, v in random_inputs(cfg, 12, seed=2).items()})
    return ["--checkpoint", str(ckpt), "--observations", str(ep), "--out",
            str(tmp_path / "m.hblob")], tmp_path / "m.hblob"


def test_when_nothing_passes_the_blob_is_fp32_and_says_why(low_dim, capsys):
    args, blob = low_dim
    assert export.main(args + ["--dtype", "auto", "--bound", "action=1e-9"]) == 0
    out = capsys.readouterr().out
    assert "gate: fp32: even fp32 fails the gate: action error" in out, out
    _, tensors, meta = read_blob_tensors(blob)
    doc = accuracy_of(meta)
    assert {t.array.dtype for t in tensors} == {np.dtype(np.float32)}
    assert doc["candidates"] == 1 and doc["bounds"]["action"] == 1e-9


@pytest.mark.parametrize("faster", ["f16", "nothing"])
def test_a_mix_that_is_not_faster_steps_back_towards_fp32(low_dim, capsys, monkeypatch, faster):
    # Timings stubbed: only mixes without int8 (or none) beat fp32.
    def tick_ms(self, precision, path=None):
        quick = faster == "f16" and "int8" not in precision.values() and \
            set(precision.values()) != {"f32"}
        return {"blob": 1.0 if quick else 2.0, "f32": 1.5, "threads": 1}
    monkeypatch.setattr(gate.Gate, "tick_ms", tick_ms)
    args, blob = low_dim
    assert export.main(args + ["--dtype", "auto"]) == 0
    out = capsys.readouterr().out
    _, tensors, meta = read_blob_tensors(blob)
    doc = accuracy_of(meta)
    assert "not faster than fp32: " in out and "int8" in out.split("not faster than fp32: ")[1]
    if faster == "f16":
        assert "f16" in doc["precision"].values(), doc["precision"]
        assert "int8" not in doc["precision"].values(), doc["precision"]
        assert doc["tick_ms"]["blob"] == 1.0
        assert all(d["kept"] == d["ticks"] for d in doc["decisions"].values())
    else:
        assert "gate: fp32: no passing mix is faster than fp32: " in out, out
        assert {t.array.dtype for t in tensors} == {np.dtype(np.float32)}


@pytest.mark.parametrize("extra,message", [
    (["--bound", "action=-1"], "--bound action: needs a positive number, got '-1'"),
    (["--bound", "speed=1"], "--bound: unknown output 'speed'"),
    (["--hydra-rt", "/nonexistent/hydra-rt"], "hydra-rt not found at /nonexistent/hydra-rt"),
    (["--held-out", "/nonexistent/episode.npz"], "/nonexistent/episode.npz: No such file")])
def test_bad_gate_input_is_one_line_exit_2(low_dim, capsys, extra, message):
    args, _ = low_dim
    assert export.main(args + ["--dtype", "auto"] + extra) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err


def test_gate_refuses_a_bad_thread_count(low_dim, capsys):
    args, blob = low_dim
    assert export.main(args[:2] + args[4:]) == 0  # no --observations: a plain f32 blob
    capsys.readouterr()
    assert gate.main([str(blob), "--observations", args[3], "--threads", "0"]) == 2
    err = capsys.readouterr().err
    assert "--threads must be in [1, 64], got 0" in err and "Traceback" not in err, err


def test_thread_limit_is_the_runtimes():
    header = os.path.join(REPO, "include", "hydra", "policy.h")
    with open(header) as f:
        limit = re.search(r"constexpr int kMaxThreads = (\d+);", f.read())
    assert limit and int(limit.group(1)) == MAX_THREADS


@pytest.mark.parametrize("extra,message", [
    (["--dtype", "auto", "--precision", "lstm=f16"], "exclude each other"),
    (["--bound", "action=1"], "--bound needs --dtype auto"),
    (["--threads", "2"], "--threads needs --dtype auto"),
    (["--held-out", "other.npz"], "--held-out needs --dtype auto"),
    (["--dtype", "auto", "--threads", "0"], "--threads must be in [1, 64], got 0")])
def test_conflicting_options_exit_2(low_dim, capsys, extra, message):
    args, _ = low_dim
    with pytest.raises(SystemExit) as e:
        export.main(args + extra)
    assert e.value.code == 2 and message in capsys.readouterr().err


def test_group_time_splits_each_stage_by_its_groups_work():
    work = {"stem": 100, "layer1": 300, "lstm": 10, "action": 1, "mode": 3}
    stages = {"preprocess:image": 0.1, "encoder:image+ego_image": 8.0, "lstm": 2.0, "heads": 1.0,
              "tick": 11.1}
    ms = gate.group_ms(work, stages)
    assert ms == pytest.approx({"stem": 2.0, "layer1": 6.0, "lstm": 2.0, "action": 0.25,
                                "mode": 0.75})
    # Here an LSTM MAC costs 10 times a conv MAC: MACs alone would rank them alike.
    assert ms["lstm"] / work["lstm"] == pytest.approx(10 * ms["stem"] / work["stem"])


def test_step_back_takes_a_group_that_can_mend_the_mix():
    # The mix fails by 12% (severity 1.12). f16 heads cost 0.02 alone: none can
    # mend it, so the bf16 layer with the most cost per ms goes back first,
    # though the heads cost more per ms.
    choice = {"layer1": "bf16", "layer3": "bf16", "post_lstm": "f16", "mode": "f16"}
    alone = {("layer1", "bf16"): 0.6, ("layer3", "bf16"): 0.36, ("post_lstm", "f16"): 0.02,
             ("mode", "f16"): 0.02}
    work = {"layer1": 4.0, "layer3": 3.5, "post_lstm": 0.05, "mode": 0.05}
    assert gate.step_back_group(choice, alone, work, 1.12) == "layer1"
    # When no group alone reaches the excess, the most cost per ms goes back.
    assert gate.step_back_group(choice, alone, work, 2.0) == "post_lstm"


def test_regain_retries_each_stepped_back_group_in_group_order():
    # The step-back left layer1 and layer2 at f32 and mode at f16; here layer1
    # in bf16 fails any mix and mode int8 fails too, the rest pass.
    choice = {"stem": "int16", "layer1": "f32", "layer2": "f32", "layer3": "bf16", "mode": "f16"}
    passed = {"stem": ["f32", "bf16", "int16"], "layer1": ["f32", "bf16"],
              "layer2": ["f32", "bf16"], "layer3": ["f32", "bf16"],
              "mode": ["f32", "f16", "int8"]}
    tried = []

    def passes(mix):
        tried.append(dict(mix))
        return mix["layer1"] == "f32" and mix["mode"] != "int8"

    got = gate.regain_steps(choice, passed, passes)
    assert got == {**choice, "layer2": "bf16"}
    # In GROUPS order, one option at a time, each from the mix kept so far.
    assert tried == [{**choice, "layer1": "bf16"}, got, {**got, "mode": "int8"}]
    # Nothing stepped back: nothing to try.
    assert gate.regain_steps({"layer1": "bf16"}, {"layer1": ["f32", "bf16"]}, passes) == \
        {"layer1": "bf16"}
