"""Normalization in the config and the blob: inputs normalized, outputs in robot units,
the same in PyTorch and hydra-rt; blobs from before it still load and check; bad maps
are named."""
import json
import os

import numpy as np
import pytest
import torch

from exporter.blob_format import Tensor, read_blob, read_blob_tensors, write_blob
from exporter.blob_to_torch import load_blob_policy
from exporter.export import export_policy
from exporter.reference import record
from hydra_cli import hydra_rt, needs_hydra_rt
from import_parity import run_reference_episode
from models.config import ModelConfig
from models.policy import random_policy

torch.set_num_threads(1)
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def tiny(**changes):
    cfg = ModelConfig.from_json(open(os.path.join(REPO, "tests/fixtures/tiny.json")).read())
    for k, v in changes.items():
        setattr(cfg, k, v)
    return cfg.validate()


def normalized_policy(gmm):
    """The tiny layout with every map set: inputs, action (and GMM means), waypoint."""
    policy = random_policy(tiny(action_head="gmm" if gmm else "deterministic"), seed=4)
    g = np.random.default_rng(0)
    stats = lambda n: (g.normal(0.0, 0.5, n), g.uniform(0.05, 2.0, n))
    policy.set_normalization(inputs={"ee_position": stats(3), "gripper_pos": stats(1)},
                             action=stats(7), waypoint=stats(7))
    return policy


@pytest.mark.parametrize("gmm", [False, True], ids=["deterministic", "gmm"])
def test_pytorch_applies_every_map(gmm):
    policy = normalized_policy(gmm)
    cfg = policy.cfg
    inputs = {"ee_position": np.array([0.3, -0.2, 0.5], np.float32),
              "gripper_pos": np.array([0.7], np.float32)}
    out = policy({k: torch.from_numpy(v)[None, None] for k, v in inputs.items()})[0]
    a = cfg.action_normalization
    np.testing.assert_allclose(out["action"][0, 0].detach().numpy(),
                               out["action_normalized"][0, 0].detach().numpy() * a["scale"]
                               + a["offset"], rtol=1e-6, atol=1e-6)
    if gmm:
        np.testing.assert_allclose(out["gmm_means"].detach().numpy(),
                                   out["gmm_means_normalized"].detach().numpy() * a["scale"]
                                   + a["offset"], rtol=1e-6, atol=1e-6)
    # The input map is (x - offset) / scale: an input at its offset is a zero input.
    m = cfg.input_normalization
    at_offset = {k: np.float32(m[k]["offset"]) for k in inputs}
    zeros = {k: np.zeros_like(v) for k, v in inputs.items()}
    plain = random_policy(tiny(action_head="gmm" if gmm else "deterministic"), seed=4)
    with torch.no_grad():
        x = policy.encode({k: torch.from_numpy(v)[None, None] for k, v in at_offset.items()})
        z = plain.encode({k: torch.from_numpy(v)[None, None] for k, v in zeros.items()})
    np.testing.assert_allclose(x.numpy(), z.numpy(), atol=1e-7)


@needs_hydra_rt
@pytest.mark.parametrize("gmm", [False, True], ids=["deterministic", "gmm"])
def test_hydra_rt_matches_pytorch_in_robot_units_and_inspect_shows_the_maps(gmm, tmp_path):
    policy = normalized_policy(gmm)
    blob, ref = tmp_path / "n.hblob", tmp_path / "n.href"
    export_policy(policy, blob, ref, ticks=12)
    config, tensors = read_blob(blob)
    assert "waypoint.mean" not in tensors and config["action_normalization"] == \
        policy.cfg.action_normalization
    r = hydra_rt("check", blob, ref)
    assert r.returncode == 0 and "12 ticks: PASS" in r.stdout, r.stdout + r.stderr
    ours, torch_out = run_reference_episode(tmp_path, blob, ref)
    for k in torch_out:
        np.testing.assert_allclose(ours[k], torch_out[k], atol=1e-4, err_msg=k)
    assert np.abs(ours["action"]).max() > 1.0  # robot units: past the tanh head's (-1, 1)
    if gmm:
        best = torch_out["gmm_logits"].argmax(-1)
        np.testing.assert_allclose(ours["gmm_means"][np.arange(12), best], ours["action"],
                                   atol=1e-6)
    r = hydra_rt("inspect", blob)
    assert r.returncode == 0, r.stderr
    m = policy.cfg.input_normalization["gripper_pos"]
    assert f"  input gripper_pos: offset [{m['offset'][0]:.6g}], scale [{m['scale'][0]:.6g}]" \
        in r.stdout
    assert "  output action: offset [" in r.stdout and "  output waypoint: offset [" in r.stdout
    assert ("(and every GMM mean)" in r.stdout) == gmm


def as_legacy_blob(blob, legacy):
    """The blob as written before the config held the waypoint's map: the map as the
    tensors waypoint.mean / waypoint.std, at the end of the table."""
    config, tensors, _ = read_blob_tensors(blob)
    w = config.pop("waypoint_normalization")
    tensors += [Tensor("waypoint.mean", np.float32(w["offset"])),
                Tensor("waypoint.std", np.float32(w["scale"]))]
    write_blob(legacy, config, tensors)


@needs_hydra_rt
def test_a_blob_from_before_the_maps_loads_checks_and_shows_its_waypoint_tensors(tmp_path):
    policy = random_policy(ModelConfig.preset("low_dim"), seed=2)
    blob, ref, legacy = tmp_path / "m.hblob", tmp_path / "m.href", tmp_path / "old.hblob"
    export_policy(policy, blob, ref, ticks=12)
    as_legacy_blob(blob, legacy)
    new, old = hydra_rt("check", blob, ref), hydra_rt("check", legacy, ref)
    assert old.returncode == 0 and "12 ticks: PASS" in old.stdout, old.stdout + old.stderr
    # The same numbers: the tensors feed the same op the config's map does.
    assert old.stdout.split("\n", 1)[1] == new.stdout.split("\n", 1)[1]
    r = hydra_rt("inspect", legacy)
    assert r.returncode == 0 and "(tensors waypoint.mean, waypoint.std)" in r.stdout, r.stderr
    back = load_blob_policy(legacy)  # the benchmark's PyTorch peer reads it too
    inputs = {k[4:]: np.array(v) for k, v in read_blob(ref)[1].items() if k.startswith("obs.")}
    np.testing.assert_allclose(record(back, inputs)["waypoint"], record(policy, inputs)["waypoint"],
                               atol=1e-5)


@needs_hydra_rt
@pytest.mark.parametrize("field, value, message", [
    ("input_normalization", {"ee_position": {"offset": [0, 0, 0], "scale": [1, 0, 1]}},
     "config field 'input_normalization.ee_position.scale' must be a list of 3 finite numbers "
     "> 0 (element 1 is 0)"),
    ("input_normalization", {"joint_pos": {"offset": [0], "scale": [1]}},
     "config field 'input_normalization.joint_pos' names no low-dim input"),
    ("action_normalization", {"offset": [0] * 6, "scale": [1] * 6},
     "config field 'action_normalization.offset' must be a list of 7 finite numbers"),
    ("action_normalization", {"offset": [0] * 7, "scale": [1] * 6 + [1e300]},
     "config field 'action_normalization.scale' must be a list of 7 finite numbers > 0 "
     "(element 6 is 1e+300)"),
    ("waypoint_normalization", {"offset": [0] * 7, "scale": [1] * 7, "mean": [0] * 7},
     "config field 'waypoint_normalization.mean' is not a known field"),
])
def test_a_bad_map_is_refused_naming_the_field(field, value, message, tmp_path):
    blob = tmp_path / "m.hblob"
    export_policy(random_policy(tiny(), seed=1), blob)
    config, tensors, _ = read_blob_tensors(blob)
    config[field] = value
    write_blob(blob, config, tensors)
    r = hydra_rt("inspect", blob)
    assert r.returncode == 2 and message in r.stderr, r.stderr
    with pytest.raises(ValueError):  # the Python twin refuses it too
        ModelConfig.from_dict(config)


def test_python_names_a_nan_or_zero_scale():
    cfg = tiny()
    cfg.action_normalization = {"offset": [0.0] * 7, "scale": [1.0] * 6 + [float("nan")]}
    with pytest.raises(ValueError, match=r"action_normalization.scale\[6\] is nan"):
        cfg.validate()
    cfg.action_normalization = None
    cfg.input_normalization = {"gripper_pos": {"offset": [0.0], "scale": [0.0]}}
    with pytest.raises(ValueError, match=r"input_normalization.gripper_pos.scale\[0\] is 0.0"):
        cfg.validate()
    assert "input_normalization" not in tiny().to_dict()  # unset maps stay out of the JSON
    assert json.loads(tiny().to_json())["format"] == "hydra-policy"
