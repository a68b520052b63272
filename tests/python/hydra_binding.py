"""Importing the built hydra_rt module from pytest: $HYDRA_BUILD_DIR/python
(default build/python); a test module importing this one is skipped when the
module was not built (no pybind11-dev or python3-dev)."""
import glob
import os
import sys

import pytest

from exporter.export import export_policy
from models.config import ModelConfig
from models.policy import random_policy

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODULE_DIR = os.path.join(os.environ.get("HYDRA_BUILD_DIR", os.path.join(REPO, "build")), "python")
if not glob.glob(os.path.join(MODULE_DIR, "hydra_rt*.so")):
    pytest.skip(f"the hydra_rt module is not built in {MODULE_DIR}", allow_module_level=True)
sys.path.insert(0, MODULE_DIR)
import hydra_rt  # noqa: E402,F401


def fixture_config(name):
    """The tests/fixtures/NAME.json model config."""
    return ModelConfig.from_json(open(os.path.join(REPO, f"tests/fixtures/{name}.json")).read())


def export_fixture(directory, name, seed=3):
    """(config, blob path as str): a seeded random policy of fixture `name` exported into `directory`."""
    cfg = fixture_config(name)
    path = os.path.join(str(directory), f"{name}.hblob")
    export_policy(random_policy(cfg, seed=seed), path)
    return cfg, path
