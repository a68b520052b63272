import re

import numpy as np
import pytest
import torch
import torch.nn as nn

from exporter.blob_format import Tensor, read_blob, read_blob_tensors, write_blob
from exporter.blob_to_torch import load_blob_policy
from exporter.export import export_policy
from exporter.fold import fold_conv_bn
from exporter.reference import record
from hydra_cli import hydra_rt, needs_hydra_rt
from models.config import ModelConfig
from models.policy import random_policy

torch.set_num_threads(1)


def test_folded_conv_equals_conv_then_batchnorm():
    torch.manual_seed(0)
    conv, bn = nn.Conv2d(5, 7, 3, padding=1, bias=False), nn.BatchNorm2d(7)
    bn.running_mean.normal_()
    bn.running_var.uniform_(0.5, 2.0)
    bn.weight.data.normal_()
    bn.bias.data.normal_()
    bn.eval()
    x = torch.randn(2, 5, 9, 8)
    w, b = fold_conv_bn(conv, bn)
    folded = nn.functional.conv2d(x, torch.from_numpy(w), torch.from_numpy(b), padding=1)
    assert torch.allclose(folded, bn(conv(x)), atol=1e-5)


def test_blob_roundtrip_keeps_config_tensors_and_alignment(tmp_path):
    arrays = {"a": np.arange(6, dtype=np.float32).reshape(2, 3), "b": np.ones(5, np.uint8)}
    path = tmp_path / "t.hblob"
    write_blob(path, {"format": "x", "k": 1}, [Tensor(n, a) for n, a in arrays.items()])
    config, tensors = read_blob(path)
    assert config == {"format": "x", "k": 1}
    for n, a in arrays.items():
        np.testing.assert_array_equal(tensors[n], a)
    with pytest.raises(ValueError, match="duplicate"):
        write_blob(path, {}, [Tensor("a", arrays["a"]), Tensor("a", arrays["a"])])
    assert read_blob_tensors(path)[2] is None and path.read_bytes()[8] == 3  # canonical layouts
    write_blob(path, {"k": 2}, [Tensor(n, a) for n, a in arrays.items()], metadata={"m": [1.5]})
    config, tensors, metadata = read_blob_tensors(path)
    assert config == {"k": 2} and metadata == {"m": [1.5]} and path.read_bytes()[8] == 3
    np.testing.assert_array_equal(tensors[0].array, arrays["a"])


def test_export_refuses_nan_weights(tmp_path):
    policy = random_policy(ModelConfig.preset("low_dim"))
    with torch.no_grad():
        policy.post_lstm.weight[0, 0] = float("nan")
    with pytest.raises(ValueError, match="post_lstm.weight holds NaN"):
        export_policy(policy, tmp_path / "m.hblob")


def test_blob_loaded_back_into_torch_reproduces_the_reference(tmp_path):
    """The benchmark's PyTorch peer runs exactly the exported bytes."""
    cfg = ModelConfig.from_json(open("tests/fixtures/small_two_camera.json").read())
    policy = random_policy(cfg, seed=2)
    export_policy(policy, tmp_path / "m.hblob", tmp_path / "m.href", ticks=12, seed=4)
    _, ref = read_blob(tmp_path / "m.href")
    inputs = {k[4:]: v for k, v in ref.items() if k.startswith("obs.")}
    again = record(load_blob_policy(tmp_path / "m.hblob"), inputs)
    for name in ("action", "mode_logits", "waypoint"):
        np.testing.assert_allclose(again[name], ref["out." + name], atol=1e-5)


# The issue's parity configs: (a) authors' layout at 84x84, (b) robomimic
# BC-RNN, (c) low-dim HYDRA.
@needs_hydra_rt
@pytest.mark.parametrize("preset", ["authors_84", "robomimic_bc_rnn", "low_dim"])
def test_cpp_runtime_matches_pytorch(tmp_path, preset):
    blob, ref = tmp_path / "m.hblob", tmp_path / "m.href"
    policy = random_policy(ModelConfig.preset(preset), seed=11)
    _, meta = export_policy(policy, blob, ref, ticks=24, seed=12)
    assert meta["resets"] == [0, 10, 20]  # crosses hidden-state resets
    r = hydra_rt("check", blob, ref)
    assert r.returncode == 0, r.stdout + r.stderr
    errors = {m.group(1): float(m.group(2))
              for m in re.finditer(r"^(\w+)\s+([0-9.e+-]+)\s", r.stdout, re.M)}
    assert errors["action"] <= 1e-4
    if preset != "robomimic_bc_rnn":
        assert errors["waypoint"] <= 1e-4
        assert "24/24 ticks agree" in r.stdout
    assert "24 ticks: PASS" in r.stdout


@needs_hydra_rt
def test_check_reports_mismatches_and_bad_input(tmp_path):
    blob, ref = tmp_path / "m.hblob", tmp_path / "m.href"
    policy = random_policy(ModelConfig.preset("low_dim"), seed=1)
    export_policy(policy, blob, ref, ticks=20, seed=2)
    config, tensors = read_blob(ref)
    tampered = {k: np.array(v) for k, v in tensors.items()}
    tampered["out.action"][7, 3] += 1e-3
    tampered["out.mode_logits"][5] = tampered["out.mode_logits"][5, ::-1]  # flip the decision
    bad_ref = tmp_path / "bad.href"
    write_blob(bad_ref, config, [Tensor(k, v) for k, v in sorted(tampered.items())])
    r = hydra_rt("check", blob, bad_ref)
    assert r.returncode == 1
    assert re.search(r"^action\s+1\.0\d*e-03.*\s7\s+MISMATCH", r.stdout, re.M), r.stdout
    assert "19/20 ticks agree" in r.stdout and "FAIL" in r.stdout
    r = hydra_rt("check", tmp_path / "missing.hblob", ref)
    assert r.returncode == 2 and "cannot open" in r.stderr
    r = hydra_rt("check", ref, ref)
    assert r.returncode == 2 and "config field 'format'" in r.stderr


# f16 and int8 (exporter/quantize.py): bounds stated in the README, measured
# against the float PyTorch policy on its own reference.
BOUNDS = {"f16": (1e-3, 1e-3), "int8": (1e-2, 5e-2)}  # (action, every output)


@needs_hydra_rt
@pytest.mark.parametrize("dtype", ["f16", "int8"])
@pytest.mark.parametrize("preset", ["authors_84", "low_dim"])
def test_quantized_blob_stays_within_the_documented_bounds(tmp_path, preset, dtype):
    blob, ref = tmp_path / "m.hblob", tmp_path / "m.href"
    policy = random_policy(ModelConfig.preset(preset), seed=11)
    export_policy(policy, blob, ref, ticks=24, seed=12, dtype=dtype)
    _, tensors = read_blob(blob)
    assert tensors["lstm.0.weight_hh"].dtype == np.float16  # int8 too: int8 convs, f16 LSTM
    if preset == "authors_84":
        conv = tensors["encoder0.trunk.layer2.0.conv1.weight"].dtype
        assert conv == {"f16": np.float32, "int8": np.int8}[dtype]
    action_bound, any_bound = BOUNDS[dtype]
    r = hydra_rt("check", blob, ref, "--atol", any_bound)
    assert r.returncode == 0, r.stdout + r.stderr
    action = float(re.search(r"^action\s+([0-9.e+-]+)", r.stdout, re.M).group(1))
    assert action <= action_bound, r.stdout
    assert "24/24 ticks agree" in r.stdout
    assert re.search(r"^\s+smallest reference margin [0-9.e+-]+ \(tick \d+\)$", r.stdout, re.M)
    r = hydra_rt("check", blob, ref)  # the tolerance defaults from the blob's precisions
    loosest = "int8" if preset == "authors_84" and dtype == "int8" else "f16"  # low_dim: no convs
    tolerance = {"int8": "5.0e-02", "f16": "1.0e-03"}[loosest]
    assert (f"tolerance {tolerance} (the documented bound of the blob's loosest precision, "
            f"{loosest}; --atol overrides)") in r.stdout, r.stdout
