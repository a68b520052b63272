"""Reference files: inputs and PyTorch eager outputs per tick, for parity checks.

Stored in the blob container with config {"format": "hydra-reference", ...}
and tensors obs.<input> [T, ...] and out.<output> [T, ...]."""
import numpy as np
import torch

from exporter.blob_format import Tensor, write_blob
from models.policy import HydraPolicy, PolicyStepper, random_observation

FORMAT = "hydra-reference"
OUTPUTS = ("action", "mode_logits", "waypoint", "gmm_means", "gmm_logits")


def random_inputs(cfg, ticks, seed):
    """[T, ...] numpy inputs: uint8 frames at native size and low-dim values."""
    g = torch.Generator().manual_seed(seed)
    obs = random_observation(cfg, batch=1, steps=ticks, generator=g)
    return {k: v[0].numpy() for k, v in obs.items()}


def record(policy: HydraPolicy, inputs):
    """Step the policy over every tick of `inputs`; returns {output: [T, ...]}."""
    stepper = PolicyStepper(policy)
    ticks = len(next(iter(inputs.values())))
    rows = []
    for t in range(ticks):
        rows.append(stepper.step({k: v[t] for k, v in inputs.items()}))
    return {k: np.stack([r[k] for r in rows]).astype(np.float32) for k in OUTPUTS if k in rows[0]}


def write_reference(path, policy: HydraPolicy, inputs, source):
    cfg = policy.cfg
    outputs = record(policy, inputs)
    ticks = len(next(iter(outputs.values())))
    resets = [t for t in range(ticks) if t % cfg.reset_every == 0]
    config = {"format": FORMAT, "ticks": ticks, "reset_every": cfg.reset_every,
              "resets": resets, "inputs": sorted(inputs), "outputs": sorted(outputs),
              "source": source}
    tensors = [Tensor("obs." + k, np.ascontiguousarray(v)) for k, v in sorted(inputs.items())]
    tensors += [Tensor("out." + k, v) for k, v in sorted(outputs.items())]
    write_blob(path, config, tensors)
    return config
