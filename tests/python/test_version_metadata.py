"""The binding's version, metadata, log callback and the options it shares
with the C++ API: lock_memory, CPU pinning, stage times, controller parameters."""
import os
import re

import numpy as np
import pytest

from exporter.reference import random_inputs
from hydra_binding import REPO, export_fixture, hydra_rt



@pytest.fixture(scope="module")
def blob(tmp_path_factory):
    cfg, path = export_fixture(tmp_path_factory.mktemp("meta"), "tiny", seed=1)
    return path, {k: v[0] for k, v in random_inputs(cfg, 1, seed=2).items()}


def test_version_is_the_headers():
    header = open(os.path.join(REPO, "include/hydra/version.h")).read()
    assert hydra_rt.__version__ == re.search(r'HYDRA_VERSION_STRING "([^"]+)"', header).group(1)


def test_metadata_and_the_load_log(blob):
    path, _ = blob
    lines = []
    hydra_rt.set_log_callback(lambda level, message: lines.append((level, message)))
    try:
        policy = hydra_rt.Policy(path, threads=2)
    finally:
        hydra_rt.set_log_callback(None)
    hydra_rt.Policy(path)
    assert lines and all(level == "info" for level, _ in lines)
    assert lines[0][1].startswith(f"loaded {path} in ")
    assert ", 2 thread(s), fast kernels, CPU level " in lines[0][1]
    assert lines[1][1].startswith("  op 0 preprocess:low_dim: ")  # then one line per op
    m = policy.metadata
    assert m["blob_version"] >= 1 and m["bytes"] == os.path.getsize(path)
    assert re.fullmatch(r"crc32:[0-9a-f]{8}", m["checksum"])
    assert m["config"]["lstm_hidden"] == 6
    assert m["metadata"]["format"] == "hydra-metadata" and "accuracy" not in m["metadata"]
    assert m["metadata"]["provenance"]["family"] == "python"
    assert m["metadata"]["provenance"]["exporter"] == "hydra-rt " + hydra_rt.__version__
    legacy = hydra_rt.Policy(os.path.join(REPO, "tests/fixtures/legacy/tiny_f32_v1.hblob"))
    assert legacy.metadata["blob_version"] == 1 and legacy.metadata["metadata"] is None


def test_lock_memory_pinning_and_stage_times(blob):
    path, inputs = blob
    plain = hydra_rt.Policy(path).step(inputs)
    policy = hydra_rt.Policy(path, threads=2, lock_memory=True, pin_first_cpu=0)
    out, times = policy.step(inputs, stage_times=True)
    assert out.action.tobytes() == plain.action.tobytes()
    assert list(times) == ["preprocess:low_dim", "lstm", "heads"]
    assert all(t >= 0 for t in times.values())
    with pytest.raises(ValueError, match="pin_first_cpu 4096: this machine has"):
        hydra_rt.Policy(path, threads=2, pin_first_cpu=4096)


def test_controller_parameters():
    out = hydra_rt.PolicyOutput(np.zeros(7), mode_logits=[1, 0], waypoint=[1, 0, 0.3, 0, 0, 0, 1])
    pose = [0, 0, 0.3, 0, 0, 0, 1]
    slow = hydra_rt.ModeMachine(controller={"max_pos_step": 0.01}).tick(out, pose, 0.0)
    assert slow["source"] == "waypoint" and slow["action"][0] == pytest.approx(0.01)
    real = hydra_rt.ModeMachine().tick(out, pose, 0.0)
    assert real["action"][0] == pytest.approx(0.025)
    with pytest.raises(ValueError, match="controller: unknown parameter 'speed'"):
        hydra_rt.ModeMachine(controller={"speed": 1.0})
