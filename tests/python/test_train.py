"""Training: the loss falls on synthetic demos, runs are seeded, checkpoints resume, the blob checks."""
import csv
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from models.checkpoint import read_policy_checkpoint
from models.datasets.episode import DatasetError
from models.synthetic_demos import make_demos, task_config
from models.train import TrainOptions, as_bc_rnn, label_episodes, train

torch.set_num_threads(1)
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HYDRA_RT = os.path.join(os.environ.get("HYDRA_BUILD_DIR", os.path.join(REPO, "build")), "hydra-rt")
LOSS_FACTOR = 3.0  # the tiny run's loss must fall at least this much (measured: ~3.5x)


def quiet(**kw):
    return TrainOptions(log_every=10 ** 9, **kw)


@pytest.fixture(scope="module")
def demos():
    return make_demos(12, seed=0)


@pytest.fixture(scope="module")
def tiny_run(demos, tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny_run")
    opts = quiet(steps=300, batch_size=16, lr=3e-3, seed=0, out_dir=str(out))
    policy, history = train(task_config(hidden=64), demos, opts)
    return out, policy, history


def mean_total(history):
    return float(np.mean([h["losses"]["total"] for h in history]))


def test_tiny_run_loss_falls(tiny_run):
    _, _, history = tiny_run
    first, last = mean_total(history[:20]), mean_total(history[-20:])
    assert first / last >= LOSS_FACTOR, f"loss {first:.4f} -> {last:.4f}"
    for part in ("action", "waypoint", "mode"):
        assert np.mean([h["losses"][part] for h in history[-20:]]) < \
            np.mean([h["losses"][part] for h in history[:20]]), part


def test_tiny_run_writes_checkpoint_losses_and_blob(tiny_run, demos):
    out, policy, _ = tiny_run
    for name in ("checkpoint_300.pt", "losses.csv", "policy.hblob", "policy.href"):
        assert (out / name).stat().st_size > 0, name
    assert len((out / "losses.csv").read_text().splitlines()) == 301
    restored, _ = read_policy_checkpoint(out / "checkpoint_300.pt")
    obs = {k: torch.from_numpy(v[None, :10]) for k, v in demos[0].obs.items()}
    with torch.no_grad():
        a, b = restored(obs)[0], policy(obs)[0]
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=0, atol=0)


@pytest.mark.skipif(not os.path.exists(HYDRA_RT), reason=f"{HYDRA_RT} not built (CI builds it first)")
def test_trained_blob_passes_hydra_rt_check(tiny_run):
    out, _, _ = tiny_run
    r = subprocess.run([HYDRA_RT, "check", str(out / "policy.hblob"), str(out / "policy.href")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_action_and_waypoint_maps_are_the_training_splits_and_in_the_blob(tiny_run, demos):
    """One action map over the relabeled sparse and the dense actions of the training demos
    (the held-out ones play no part), written into the blob's config."""
    from exporter.blob_format import read_blob
    from models.datasets.sequences import action_stats, waypoint_stats
    out, policy, _ = tiny_run
    labeled = label_episodes(demos, policy.cfg, quiet())
    offset, scale = action_stats(labeled)
    config, _ = read_blob(out / "policy.hblob")
    np.testing.assert_array_equal(config["action_normalization"]["offset"], offset)
    np.testing.assert_array_equal(config["action_normalization"]["scale"], scale)
    mean, std = waypoint_stats(labeled)
    np.testing.assert_array_equal(config["waypoint_normalization"]["scale"], std)
    # The relabeled sparse-step actions lie inside the map's [-1, 1] like the dense ones.
    for lab in labeled:
        z = (lab.actions - offset) / scale
        assert np.abs(z[lab.modes == 0]).max() <= 1.0 and np.abs(z[lab.modes == 1]).max() <= 1.0
    # The policy's actions come out in robot units: its normalized output mapped back.
    obs = {k: torch.from_numpy(v[None, :10]) for k, v in demos[0].obs.items()}
    with torch.no_grad():
        o = policy(obs)[0]
    np.testing.assert_allclose(o["action"].numpy(), o["action_normalized"].numpy() * scale + offset,
                               rtol=1e-6, atol=1e-7)


def weights(policy):
    return {k: v.clone() for k, v in policy.state_dict().items()}


def test_seeded_runs_and_resume_are_identical(demos, tmp_path):
    cfg = task_config(hidden=16)
    a, _ = train(cfg, demos, quiet(steps=20, seed=3))
    b, _ = train(cfg, demos, quiet(steps=20, seed=3, out_dir=str(tmp_path), checkpoint_every=10,
                                   export=False))
    resumed, hist = train(cfg, demos, quiet(steps=20, seed=3, resume=str(tmp_path / "checkpoint_10.pt")))
    other, _ = train(cfg, demos, quiet(steps=20, seed=4))
    assert [h["step"] for h in hist] == list(range(11, 21))
    for k, v in weights(a).items():
        assert torch.equal(v, b.state_dict()[k]), k
        assert torch.equal(v, resumed.state_dict()[k]), k
    assert any(not torch.equal(v, other.state_dict()[k]) for k, v in weights(a).items())


def test_bc_rnn_baseline_trains_on_demonstrated_actions(demos):
    cfg = as_bc_rnn(task_config(hidden=32))
    assert cfg.mode_hidden is None and cfg.sparse_hidden is None
    labeled = label_episodes(demos, cfg, TrainOptions())
    for lab, ep in zip(labeled, demos):
        np.testing.assert_array_equal(lab.actions, ep.actions)
        assert lab.modes.min() == 1
    policy, history = train(cfg, demos, quiet(steps=60, batch_size=16, lr=3e-3))
    assert policy.mode_net is None and policy.sparse_net is None
    assert set(history[0]["losses"]) == {"action", "total"}
    assert mean_total(history[-10:]) < 0.5 * mean_total(history[:10])


def test_hydra_relabels_sparse_actions(demos):
    labeled = label_episodes(demos[:2], task_config(hidden=16), TrainOptions())
    for lab, ep in zip(labeled, demos):
        sparse = lab.modes == 0
        assert sparse.any() and (~sparse).any()
        np.testing.assert_array_equal(lab.actions[~sparse], ep.actions[~sparse])
        assert not np.allclose(lab.actions[sparse, :3], ep.actions[sparse, :3])


@pytest.fixture(scope="module")
def image_run(tmp_path_factory):
    """Two steps on 64x64 frames (crop 58: a 2x2 trunk map, so keypoints see the image)."""
    out = tmp_path_factory.mktemp("image_run")
    eps = make_demos(2, seed=1, image_size=64)
    cfg = task_config(image_size=64, hidden=16, keypoints=4)
    seen = []
    from models import policy as policy_module
    real = policy_module.CameraEncoder.forward

    def spy(self, x):
        seen.append((self.training, tuple(x.shape[-2:])))
        return real(self, x)

    policy_module.CameraEncoder.forward = spy
    try:
        _, history = train(cfg, eps, quiet(steps=2, batch_size=2, horizon=3, out_dir=str(out)))
    finally:
        policy_module.CameraEncoder.forward = real
    return out, seen, history


def test_image_policy_trains_on_random_crops(image_run):
    _, seen, history = image_run
    # 2 training steps in train mode (random crops) at the crop size; then the exporter's eval ticks
    assert seen[:2] == [(True, (58, 58))] * 2
    assert all(not training for training, _ in seen[2:]) and len(seen) > 2
    assert all(np.isfinite(h["losses"]["total"]) for h in history)


@pytest.mark.skipif(not os.path.exists(HYDRA_RT), reason=f"{HYDRA_RT} not built (CI builds it first)")
def test_trained_image_blob_passes_hydra_rt_check(image_run):
    out, _, _ = image_run
    r = subprocess.run([HYDRA_RT, "check", str(out / "policy.hblob"), str(out / "policy.href")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_config_and_data_must_agree(demos):
    cfg = task_config(hidden=16)
    cfg.low_dim[3].dim = 14
    with pytest.raises(DatasetError, match=r"demo demo_0: key 'obs/object': shape \(\d+, 8\), config says \[N, 14\]"):
        train(cfg, demos, quiet(steps=1))


def test_command_line_generates_trains_and_exports(tmp_path):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    run = lambda *args: subprocess.run([sys.executable, "-m", *args], cwd=REPO, env=env,
                                       capture_output=True, text=True, timeout=300)
    r = run("models.synthetic_demos", "--out", str(tmp_path / "d.hdf5"), "--demos", "3",
            "--config-out", str(tmp_path / "m.json"), "--hidden", "16", "--valid-fraction", "0.34")
    assert r.returncode == 0, r.stderr
    r = run("models.train", "--data", str(tmp_path / "d.hdf5"), "--config", str(tmp_path / "m.json"),
            "--out", str(tmp_path / "run"), "--steps", "5", "--log-every", "1",
            "--filter-key", "train", "--valid-key", "valid", "--checkpoint-every", "2")
    assert r.returncode == 0, r.stderr
    assert "5 steps in" in r.stdout and "step 5/5" in r.stderr
    assert "validation loss" in r.stdout and "on 1 held-out demos (mask/valid)" in r.stdout
    assert (tmp_path / "run" / "policy.hblob").exists() and (tmp_path / "run" / "checkpoint_5.pt").exists()
    with open(tmp_path / "run" / "losses.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["step"] for r in rows if r["valid_total"]] == ["2", "4", "5"]  # each checkpoint
    assert float(rows[-1]["valid_total"]) > 0
    import matplotlib.image
    assert matplotlib.image.imread(tmp_path / "run" / "loss.png").shape[:2] == (450, 800)


def test_validation_loss_is_the_loss_over_every_held_out_step(tiny_run, demos):
    from models.datasets.sequences import SequenceSampler, waypoint_stats
    from models.train import validation_loss
    _, policy, _ = tiny_run
    opts = quiet(horizon=10)
    labeled = label_episodes(demos[:2], policy.cfg, opts)
    w, a = policy.cfg.waypoint_normalization, policy.cfg.action_normalization
    mean, std = np.float32(w["offset"]), np.float32(w["scale"])
    action_map = np.float32(a["offset"]), np.float32(a["scale"])
    sampler = SequenceSampler(labeled, opts.horizon, 4, mean, std, action_map=action_map)
    steps = sum(len(ep) for ep in labeled)
    batches = list(sampler.sweep())
    assert sum(float(b["mask"].sum()) for b in batches) == steps  # every step once
    got = validation_loss(policy, sampler, torch.device("cpu"), opts)
    # Batches of 4 windows weigh like one batch of them all (the loss terms are masked means).
    one = SequenceSampler(labeled, opts.horizon, len(batches) * 4, mean, std, action_map=action_map)
    want = validation_loss(policy, one, torch.device("cpu"), opts)
    assert got.keys() == want.keys() and got["total"] > 0
    for k in got:
        assert got[k] == pytest.approx(want[k], rel=1e-5), k
    assert not policy.training  # left in the mode it came in


def test_gmm_action_head_trains_on_its_likelihood(demos):
    import dataclasses
    cfg = dataclasses.replace(task_config(hidden=32), action_head="gmm", gmm_modes=3)
    policy, history = train(cfg, demos, quiet(steps=80, batch_size=16, lr=3e-3))
    assert policy.cfg.action_head == "gmm"
    first, last = (np.mean([h["losses"]["action"] for h in part]) for part in (history[:10], history[-10:]))
    assert last < first - 1.0  # a negative log-likelihood: it falls by nats, not by a factor


def test_mode_smoothing_option_softens_labels(demos):
    hard, soft = (label_episodes(demos[:1], task_config(hidden=16), TrainOptions(mode_smoothing=n))[0]
                  for n in (1, 5))
    np.testing.assert_array_equal(hard.mode_targets, hard.modes)
    fractional = (soft.mode_targets > 0) & (soft.mode_targets < 1)
    assert fractional.sum() == 3 * 4  # 3 mode switches, each smeared over 4 steps by a width-5 box
