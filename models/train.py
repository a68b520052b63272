"""Train a HYDRA (or BC-RNN) policy from click-labelled demonstrations; end with a blob.

    /usr/bin/python3 -m models.train --data demos.hdf5 --config model.json --out runs/x [--steps N]
        [--filter-key train --valid-key valid]   (train on mask/train, report the loss on mask/valid)
    /usr/bin/python3 -m models.torchrun --standalone --nproc_per_node 2 -m models.train ...
        (data-parallel; models.torchrun is torchrun with the fix Debian's torch needs)

Pipeline: read demos -> relabel (modes, waypoints, sparse actions via the
waypoint controller) -> normalization statistics of the training split
(actions min-max per dim as robomimic, --action-normalization; waypoints
z-scored), stored in the policy's config and so in the blob, whose outputs
are in robot units -> B x H sequence batches of normalized targets -> Adam on
L = L_a + beta L_m (the paper's gamma = 0.5, beta = 0.01 by default)
-> checkpoints, losses.csv and loss.png (with the validation loss on the held-out
demos, evaluated at each checkpoint) -> exporter (out/policy.hblob + out/policy.href).

Determinism: the batch and the crop randomness of step s on rank r are drawn
from streams seeded by (seed, r, s), so a run and its resume from any
checkpoint give the same weights. Under torchrun every rank samples its own
batches; DistributedDataParallel averages gradients (gloo on CPU, nccl on GPU).
"""
import argparse
import csv
import dataclasses
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Dict, Optional

import numpy as np
import torch

from models.augment import parse_noise
from models.checkpoint import TRUST_FLAG, read_policy_checkpoint, save_policy_checkpoint
from models.config import ModelConfig
from models.datasets.convert import read_dataset
from models.datasets.episode import DatasetError
from models.errors import error_message
from models.datasets.sequences import (ACTION_NORMALIZATIONS, SequenceSampler, action_stats,
                                       waypoint_stats)
from models.loss import hydra_loss
from models.policy import HydraPolicy
from models.progress import ProgressBar
from models.relabel import ProprioKeys, relabel_episode
from models.waypoint_controller import WaypointController, WaypointControllerParams

CONTROLLERS = {"real": WaypointControllerParams.real_robot, "sim": WaypointControllerParams.sim}


@dataclass
class TrainOptions:
    steps: int = 1000
    batch_size: int = 8          # B (paper, real robot: 8)
    horizon: int = 10            # H
    lr: float = 1e-4
    gamma: float = 0.5           # the paper's mode weighting (Sec. 4.2)
    beta: float = 0.01           # the paper's mode-loss weight
    action_normalization: str = "min_max"  # or "none" (models/datasets/sequences.py)
    seed: int = 0
    device: str = ""             # "" -> cuda when available, else cpu
    mode_smoothing: int = 1      # box kernel size n (1 = hard labels)
    sparse_noise: Dict[str, float] = field(default_factory=dict)  # {obs key: std}, sparse steps only
    controller: str = "real"     # waypoint controller limits for sparse-step relabeling
    proprio: ProprioKeys = field(default_factory=ProprioKeys)
    out_dir: Optional[str] = None
    checkpoint_every: int = 0    # 0: only the final checkpoint
    resume: Optional[str] = None
    trust_checkpoint: bool = False  # unpickle --resume without the allow-list
    export: bool = True          # write out_dir/policy.hblob + policy.href at the end
    reference_ticks: int = 24
    log_every: int = 50


def as_bc_rnn(cfg: ModelConfig) -> ModelConfig:
    """The BC-RNN baseline: the same network without mode head and SparseNet."""
    return dataclasses.replace(cfg, mode_hidden=None, sparse_hidden=None, waypoint_gripper=False)


def is_hydra(cfg: ModelConfig):
    if (cfg.mode_hidden is None) != (cfg.sparse_hidden is None):
        raise ValueError("config must have both a mode head and SparseNet (HYDRA) or neither (BC-RNN)")
    return cfg.mode_hidden is not None


def check_inputs(episodes, cfg: ModelConfig):
    """Every config input exists in every demo with the configured size."""
    for ep in episodes:
        for d in cfg.low_dim:
            x = ep.obs.get(d.name)
            if x is None:
                raise DatasetError(f"demo {ep.name}: key 'obs/{d.name}': missing (config input)")
            if x.ndim != 2 or x.shape[1] != d.dim:
                raise DatasetError(f"demo {ep.name}: key 'obs/{d.name}': shape {x.shape}, "
                                   f"config says [N, {d.dim}]")
        for cam in cfg.cameras:
            x = ep.obs.get(cam.name)
            if x is None or x.dtype != np.uint8 or x.shape[1:] != (cam.height, cam.width, 3):
                got = "missing" if x is None else f"{x.dtype} {x.shape}"
                raise DatasetError(f"demo {ep.name}: key 'obs/{cam.name}': {got}, config says "
                                   f"uint8 [N, {cam.height}, {cam.width}, 3]")
        if ep.actions.shape[1] != cfg.action_dim:
            raise DatasetError(f"demo {ep.name}: key 'actions': dim {ep.actions.shape[1]}, "
                               f"config says {cfg.action_dim}")


def input_names(cfg: ModelConfig):
    return [c.name for c in cfg.cameras] + [d.name for d in cfg.low_dim]


def label_episodes(episodes, cfg: ModelConfig, opts: TrainOptions):
    controller = WaypointController(CONTROLLERS[opts.controller]())
    names = input_names(cfg)
    out = []
    for ep in episodes:
        lab = relabel_episode(ep, controller, opts.proprio, cfg.waypoint_gripper,
                              opts.mode_smoothing, dense_only=not is_hydra(cfg))
        lab.obs = {k: lab.obs[k] for k in names}
        out.append(lab)
    return out


def to_device(batch, device):
    t = lambda a: torch.from_numpy(np.ascontiguousarray(a)).to(device)
    out = {k: t(v) for k, v in batch.items() if k != "obs"}
    out["obs"] = {k: t(v) for k, v in batch["obs"].items()}
    return out


def step_seed(seed, rank, step):
    return ((seed * 1_000_003 + rank) * 1_000_003 + step) % (2 ** 63)


class Distributed:
    """torchrun's environment (WORLD_SIZE, RANK, LOCAL_RANK), or a single process."""

    def __init__(self, device):
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.device = torch.device(device or ("cuda" if torch.cuda.is_available() else "cpu"))
        if self.world > 1:
            if self.device.type == "cuda":
                self.device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", "0")))
                torch.cuda.set_device(self.device)
            if not torch.distributed.is_initialized():
                backend = "nccl" if self.device.type == "cuda" else "gloo"
                torch.distributed.init_process_group(backend)

    def wrap(self, model):
        if self.world == 1:
            return model
        ids = [self.device.index] if self.device.type == "cuda" else None
        return torch.nn.parallel.DistributedDataParallel(model, device_ids=ids)

    @property
    def main(self):
        return self.rank == 0


def reference_observations(episodes, ticks):
    """The first `ticks` steps of the first long-enough demo (None: the exporter's random ticks)."""
    for ep in episodes:
        if len(ep) >= ticks:
            return {k: np.ascontiguousarray(v[:ticks]) for k, v in ep.obs.items()}
    return None


def write_losses(path, history):
    """One row per step; valid_<part> columns hold the validation loss where it was evaluated."""
    valid = next((h["valid"] for h in history if "valid" in h), {})
    fields = ["step"] + list(history[0]["losses"]) + [f"valid_{k}" for k in valid]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, restval="")
        w.writeheader()
        for h in history:
            w.writerow({"step": h["step"], **h["losses"],
                        **{f"valid_{k}": v for k, v in h.get("valid", {}).items()}})


def plot_losses(path, history):
    """The training loss terms per step and the validation total, as a PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    steps = [h["step"] for h in history]
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=100)
    for part in history[0]["losses"]:
        ax.plot(steps, [h["losses"][part] for h in history], label=f"train {part}",
                linewidth=2 if part == "total" else 1)
    valid = [(h["step"], h["valid"]["total"]) for h in history if "valid" in h]
    if valid:
        ax.plot(*zip(*valid), "o-", color="black", label="validation total")
    if all(v > 0 for h in history for v in h["losses"].values()):
        ax.set_yscale("log")
    ax.set_xlabel("step")
    ax.set_ylabel("loss")
    ax.set_title("HYDRA training loss")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def validation_loss(policy, sampler, device, opts):
    """The loss terms over every step of the held-out demos (eval mode, no noise)."""
    was_training = policy.training
    policy.eval()
    sums, weight = {}, 0.0
    with torch.no_grad():
        for batch in sampler.sweep():
            batch = to_device(batch, device)
            out, _ = policy(batch["obs"])
            _, parts = hydra_loss(out, batch, opts.gamma, opts.beta)
            n = float(batch["mask"].sum())
            for k, v in parts.items():
                sums[k] = sums.get(k, 0.0) + n * float(v)
            weight += n
    policy.train(was_training)
    return {k: v / weight for k, v in sums.items()}


def train(cfg: ModelConfig, episodes, opts: TrainOptions, valid_episodes=None):
    """Returns (policy on CPU in eval mode, history [{'step', 'losses'}] of this rank).
    With valid_episodes (held out), rank 0's entries at each checkpoint step and the last
    step also hold 'valid': the loss terms over every step of them."""
    check_inputs(episodes, cfg)
    if valid_episodes:
        check_inputs(valid_episodes, cfg)
    dist = Distributed(opts.device)
    if dist.device.type == "cuda":
        torch.backends.cudnn.deterministic = True
        torch.backends.cudnn.benchmark = False
    labeled = label_episodes(episodes, cfg, opts)
    mean, std = waypoint_stats(labeled)
    action_map = action_stats(labeled, opts.action_normalization)
    sampler = SequenceSampler(labeled, opts.horizon, opts.batch_size, mean, std, opts.seed,
                              dist.rank, opts.sparse_noise, action_map=action_map)
    valid = SequenceSampler(label_episodes(valid_episodes, cfg, opts), opts.horizon,
                            opts.batch_size, mean, std, action_map=action_map) \
        if valid_episodes and dist.main else None
    torch.manual_seed(opts.seed)
    policy = HydraPolicy(cfg)
    policy.set_normalization(action=action_map,
                             waypoint=(mean, std) if policy.sparse_net is not None else None)
    optimizer = torch.optim.Adam(policy.parameters(), lr=opts.lr)
    start = 0
    if opts.resume:
        resumed, ckpt = read_policy_checkpoint(opts.resume, opts.trust_checkpoint)
        policy.load_state_dict(resumed.state_dict())
        optimizer.load_state_dict(ckpt["optimizer"])
        start = ckpt["step"]
    policy.to(dist.device)
    for s in optimizer.state.values():  # Adam moments follow the parameters' device
        for k, v in s.items():
            if torch.is_tensor(v) and k != "step":
                s[k] = v.to(dist.device)
    model = dist.wrap(policy)
    model.train()
    if opts.out_dir and dist.main:
        os.makedirs(opts.out_dir, exist_ok=True)
    bar = ProgressBar(opts.steps, start=start, every=opts.log_every) if dist.main else None
    history = []
    for step in range(start, opts.steps):
        batch = to_device(sampler.sample(step), dist.device)
        torch.manual_seed(step_seed(opts.seed, dist.rank, step))  # random crops
        out, _ = model(batch["obs"])
        loss, parts = hydra_loss(out, batch, opts.gamma, opts.beta)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        losses = {k: float(v) for k, v in parts.items()}
        history.append({"step": step + 1, "losses": losses})
        if bar:
            bar.update(losses)
        done = step + 1 == opts.steps
        at_checkpoint = done or (opts.checkpoint_every and (step + 1) % opts.checkpoint_every == 0)
        if valid and at_checkpoint:
            history[-1]["valid"] = validation_loss(policy, valid, dist.device, opts)
        if opts.out_dir and dist.main and at_checkpoint:
            save_policy_checkpoint(os.path.join(opts.out_dir, f"checkpoint_{step + 1}.pt"),
                                   policy, optimizer=optimizer.state_dict(), step=step + 1,
                                   options=dataclasses.asdict(opts))
    if bar:
        bar.close()
    policy = policy.cpu().eval()
    if opts.out_dir and dist.main and history:
        write_losses(os.path.join(opts.out_dir, "losses.csv"), history)
        plot_losses(os.path.join(opts.out_dir, "loss.png"), history)
    if opts.out_dir and dist.main and opts.export:
        from exporter.export import export_policy
        final = os.path.join(opts.out_dir, f"checkpoint_{opts.steps}.pt")
        export_policy(policy, os.path.join(opts.out_dir, "policy.hblob"),
                      os.path.join(opts.out_dir, "policy.href"),
                      observations=reference_observations(labeled, opts.reference_ticks),
                      ticks=opts.reference_ticks, seed=opts.seed,
                      origin=("hydra", final if os.path.exists(final) else None))
    return policy, history


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", required=True, help="robomimic .hdf5 or a directory of per-episode .npz")
    p.add_argument("--filter-key", help="HDF5: train on the demos in mask/<key> (e.g. train)")
    p.add_argument("--valid-key", help="HDF5: report the loss on the held-out demos in mask/<key> "
                   "(e.g. valid; models.datasets.convert --valid-fraction writes it)")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--config", help="model config JSON")
    src.add_argument("--preset", help="a models.config preset (authors_84, low_dim, ...)")
    p.add_argument("--bc-rnn", action="store_true", help="baseline: drop the mode head and SparseNet")
    p.add_argument("--out", required=True, help="output directory (checkpoints, losses.csv, blob)")
    d = TrainOptions()
    p.add_argument("--steps", type=int, default=d.steps)
    p.add_argument("--batch-size", type=int, default=d.batch_size)
    p.add_argument("--horizon", type=int, default=d.horizon)
    p.add_argument("--lr", type=float, default=d.lr)
    p.add_argument("--gamma", type=float, default=d.gamma)
    p.add_argument("--beta", type=float, default=d.beta)
    p.add_argument("--action-normalization", choices=ACTION_NORMALIZATIONS,
                   default=d.action_normalization,
                   help="per-dim action normalization on the training split: min_max to [-1, 1] "
                   "as robomimic (default), or none (raw actions)")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--device", default=d.device, help="cpu, cuda (default: cuda when available)")
    p.add_argument("--mode-smoothing", type=int, default=d.mode_smoothing, help="box kernel size (odd)")
    p.add_argument("--sparse-noise", default="",
                   help="proprio noise on sparse steps, e.g. ee_position=0.005,ee_orientation=0.0005")
    p.add_argument("--controller", choices=sorted(CONTROLLERS), default=d.controller)
    p.add_argument("--position-key", default=d.proprio.position)
    p.add_argument("--orientation-key", default=d.proprio.orientation)
    p.add_argument("--gripper-key", default=d.proprio.gripper)
    p.add_argument("--checkpoint-every", type=int, default=d.checkpoint_every)
    p.add_argument("--resume", help="checkpoint to continue from")
    p.add_argument(TRUST_FLAG, dest="trust_checkpoint", action="store_true",
                   help="load --resume even if it names types other than weights (runs its code)")
    p.add_argument("--no-export", action="store_true")
    p.add_argument("--log-every", type=int, default=d.log_every)
    return p.parse_args(argv)


def main(argv=None):
    a = parse_args(argv)
    try:
        return run(a)
    except (OSError, ValueError) as e:  # DatasetError and CheckpointError are ValueErrors
        print(f"train: {error_message(e)}", file=sys.stderr)
        return 2


def run(a):
    cfg = ModelConfig.preset(a.preset) if a.preset else ModelConfig.from_json(open(a.config).read())
    if a.bc_rnn:
        cfg = as_bc_rnn(cfg)
    proprio = ProprioKeys(a.position_key, a.orientation_key, a.gripper_key)
    needed = set(input_names(cfg)) | {proprio.position, proprio.orientation}
    if cfg.waypoint_gripper:
        needed.add(proprio.gripper)
    read = lambda key: read_dataset(a.data, filter_key=key, obs_keys=sorted(needed),
                                    image_shapes={c.name: (c.height, c.width) for c in cfg.cameras})
    episodes = read(a.filter_key)
    valid_episodes = read(a.valid_key) if a.valid_key else None
    opts = TrainOptions(
        steps=a.steps, batch_size=a.batch_size, horizon=a.horizon, lr=a.lr, gamma=a.gamma,
        beta=a.beta, action_normalization=a.action_normalization, seed=a.seed, device=a.device,
        mode_smoothing=a.mode_smoothing,
        sparse_noise=parse_noise(a.sparse_noise), controller=a.controller,
        proprio=proprio,
        out_dir=a.out, checkpoint_every=a.checkpoint_every, resume=a.resume, trust_checkpoint=a.trust_checkpoint,
        export=not a.no_export, log_every=a.log_every)
    t0 = time.monotonic()
    _, history = train(cfg, episodes, opts, valid_episodes)
    if int(os.environ.get("RANK", "0")) == 0 and history:
        first, last = history[0]["losses"]["total"], history[-1]["losses"]["total"]
        valid = history[-1].get("valid")
        print(f"{len(history)} steps in {time.monotonic() - t0:.1f} s: loss {first:.4g} -> {last:.4g}"
              + (f"; validation loss {valid['total']:.4g} on {len(valid_episodes)} held-out demos "
                 f"(mask/{a.valid_key})" if valid else "")
              + f"; wrote {a.out} (loss plot {os.path.join(a.out, 'loss.png')})")
    if torch.distributed.is_initialized():
        torch.distributed.destroy_process_group()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
