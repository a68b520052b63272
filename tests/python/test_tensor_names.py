"""The tensor-name table (exporter/tensor_names.py) is the one source of the
blob's names: its C++ twin is generated from it, the exporter writes exactly
its names and the C++ builder reads exactly them (a missing or unused tensor
fails the load)."""
import os

import pytest

from exporter.export import export_policy
from exporter.fold import policy_tensors
from exporter.tensor_names import cpp_source, module, tensor_group, with_suffix
from hydra_cli import hydra_rt, needs_hydra_rt
from models.config import ModelConfig
from models.policy import random_policy

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_the_cpp_table_is_generated_from_the_python_one():
    with open(os.path.join(REPO, "runtime", "net", "tensor_names.inc")) as f:
        assert f.read() == cpp_source(), "run: python3 -m exporter.tensor_names > " \
                                         "runtime/net/tensor_names.inc"


def test_names_and_groups_come_from_the_table():
    assert with_suffix(module("block_conv", trunk=1, stage=3, block=0, conv="downsample"),
                       "weight") == "encoder1.trunk.layer3.0.downsample.weight"
    assert tensor_group("encoder1.trunk.layer3.0.downsample.weight") == "layer3"
    assert tensor_group(with_suffix(module("lstm", layer=1), "weight_hh")) == "lstm"
    assert tensor_group(with_suffix(module("mlp", head="sparse", index=2), "weight")) == "sparse"
    assert tensor_group(with_suffix(module("gmm_mean"), "weight")) == "action"
    assert tensor_group(with_suffix(module("mlp", head="mode", index=0), "bias")) is None
    assert tensor_group(with_suffix(module("keypoints", trunk=0), "weight")) is None
    assert tensor_group("encoder0.trunk.layer5.0.conv1.weight") is None  # no such stage


CONFIGS = {
    "authors_84": lambda: ModelConfig.preset("authors_84"),  # 2 cameras, shared trunk
    "robomimic_bc_rnn": lambda: ModelConfig.preset("robomimic_bc_rnn"),  # feature Linear
    "low_dim": lambda: ModelConfig.preset("low_dim"),
    "small_gmm": lambda: ModelConfig.from_json(
        open(os.path.join(REPO, "tests", "fixtures", "small_gmm.json")).read()),
}


@needs_hydra_rt
@pytest.mark.parametrize("name", CONFIGS)
def test_the_builder_reads_exactly_the_names_the_exporter_writes(tmp_path, name):
    policy = random_policy(CONFIGS[name](), seed=2)
    names = set(policy_tensors(policy))
    export_policy(policy, tmp_path / "m.hblob")
    r = hydra_rt("inspect", tmp_path / "m.hblob")
    assert r.returncode == 0, r.stderr  # no tensor missing, none unused
    listed = {line.split()[0] for line in r.stdout.splitlines()
              if line.startswith("  ") and line.split()[0] in names}
    assert listed == names
