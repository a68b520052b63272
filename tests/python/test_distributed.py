"""Data-parallel training: 2 CPU processes under torchrun (gloo) end with identical weights.

Launched through models.torchrun (torchrun with the Python 3.11 fix for Debian's torch 1.13)."""
import os
import socket
import subprocess
import sys

import torch

from models.policy import HydraPolicy
from models.synthetic_demos import task_config

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_two_cpu_ranks_end_with_identical_weights(tmp_path):
    cmd = [sys.executable, "-m", "models.torchrun", "--nnodes", "1", "--nproc_per_node", "2",
           "--master_addr", "127.0.0.1", "--master_port", str(free_port()),
           os.path.join(HERE, "ddp_worker.py"), str(tmp_path)]
    env = dict(os.environ, OMP_NUM_THREADS="1", CUDA_VISIBLE_DEVICES="")
    r = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    r0, r1 = (torch.load(tmp_path / f"rank{i}.pt") for i in (0, 1))
    assert r0["world"] == r1["world"] == 2
    # Each rank trained on its own batches (local losses differ) ...
    assert r0["losses"] != r1["losses"]
    # ... yet gradient averaging kept the replicas equal, and training moved them.
    torch.manual_seed(0)
    init = HydraPolicy(task_config(hidden=16)).state_dict()
    moved = False
    for k, v in r0["state_dict"].items():
        assert torch.equal(v, r1["state_dict"][k]), k
        moved |= not torch.equal(v, init[k])
    assert moved
