"""PyTorch peer for `hydra-rt bench`: the same blob, the same inputs, one tick
at a time with the LSTM state carried: eager, torch.jit + optimize_for_inference,
and quantize_dynamic (int8 Linear / LSTM weights) + jit + optimize_for_inference.

usage: python3 bench/pytorch_peer.py MODEL REFERENCE [--ticks N] [--threads T] [--json]"""
import argparse
import json
import os
import statistics
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)

import numpy as np  # noqa: E402
import torch  # noqa: E402

from exporter.blob_format import read_blob  # noqa: E402
from exporter.blob_to_torch import load_blob_policy  # noqa: E402


def blas_library():
    """The BLAS shared object PyTorch actually loaded (Debian: reference vs OpenBLAS)."""
    torch.mm(torch.ones(64, 64), torch.ones(64, 64))
    with open("/proc/self/maps") as f:
        libs = {line.split()[-1] for line in f if "blas" in line.lower() and ".so" in line}
    return ", ".join(sorted(libs)) or "none found"


class OneTick(torch.nn.Module):
    """Single-step graph with explicit LSTM state in and out (jit-traceable)."""

    def __init__(self, policy):
        super().__init__()
        self.policy = policy
        self.names = [c.name for c in policy.cfg.cameras] + [d.name for d in policy.cfg.low_dim]

    def forward(self, inputs, h, c):
        obs = {n: x[None, None] for n, x in zip(self.names, inputs)}
        out, (h2, c2) = self.policy(obs, (h, c))
        return out["action"], h2, c2


def time_ticks(fn, ticks, warmup):
    samples = []
    for t in range(warmup + ticks):
        t0 = time.perf_counter()
        fn(t)
        if t >= warmup:
            samples.append(time.perf_counter() - t0)
    samples.sort()
    return {"median": 1e3 * statistics.median(samples),
            "p99": 1e3 * samples[min(len(samples) - 1, int(0.99 * (len(samples) - 1) + 0.5))],
            "max": 1e3 * samples[-1]}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("reference")
    ap.add_argument("--ticks", type=int, default=100)
    ap.add_argument("--warmup", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    policy = load_blob_policy(args.model)
    cfg = policy.cfg
    _, ref = read_blob(args.reference)
    names = [c.name for c in cfg.cameras] + [d.name for d in cfg.low_dim]
    inputs = [torch.from_numpy(np.array(ref["obs." + n])) for n in names]
    n_ref = inputs[0].shape[0]
    zeros = torch.zeros(cfg.lstm_layers, 1, cfg.lstm_hidden)
    tick_module = OneTick(policy).eval()
    results = {"blas": blas_library(), "threads": args.threads, "torch": torch.__version__}
    with torch.no_grad():
        example = ([x[0] for x in inputs], zeros, zeros)
        def jit_ofi(module):
            return torch.jit.optimize_for_inference(
                torch.jit.trace(module, example, check_trace=False))

        dynamic = torch.ao.quantization.quantize_dynamic(
            tick_module, {torch.nn.Linear, torch.nn.LSTM}, dtype=torch.qint8)
        modules = (("eager", tick_module), ("jit_ofi", jit_ofi(tick_module)),
                   ("dynamic_int8_jit_ofi", jit_ofi(dynamic)))
        for label, module in modules:
            state = {"h": zeros, "c": zeros}

            def step(t, module=module, state=state):
                if t % cfg.reset_every == 0:
                    state["h"], state["c"] = zeros, zeros
                _, state["h"], state["c"] = module([x[t % n_ref] for x in inputs],
                                                   state["h"], state["c"])
            results[label] = time_ticks(step, args.ticks, args.warmup)
    if args.json:
        print(json.dumps(results))
    else:
        print(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
