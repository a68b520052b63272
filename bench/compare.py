"""hydra-rt vs PyTorch on one exported model, measured in the same run.

usage: python3 bench/compare.py MODEL REFERENCE [--hydra-rt PATH] [--ticks N] [--json]
Prints hydra-rt's per-stage table, then a ratio table (ratio = hydra-rt / peer
median tick; below 1 means hydra-rt is faster)."""
import argparse
import json
import os
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("reference")
    ap.add_argument("--hydra-rt", default=os.path.join(REPO, "build", "hydra-rt"))
    ap.add_argument("--ticks", type=int, default=200)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    base = [args.hydra_rt, "bench", args.model, "--reference", args.reference,
            "--ticks", str(args.ticks)]
    table = subprocess.run(base, check=True, capture_output=True, text=True).stdout
    ours = json.loads(subprocess.run(base + ["--json"], check=True, capture_output=True,
                                     text=True).stdout)
    peer = json.loads(subprocess.run(
        [sys.executable, os.path.join(REPO, "bench", "pytorch_peer.py"), args.model,
         args.reference, "--ticks", str(max(50, args.ticks // 2)), "--threads", "1", "--json"],
        check=True, capture_output=True, text=True).stdout)
    rows = [("hydra-rt fp32, 1 thread", ours["tick_ms"]),
            ("PyTorch eager, 1 thread", peer["eager"]),
            ("PyTorch jit+optimize_for_inference, 1 thread", peer["jit_ofi"])]
    if args.json:
        print(json.dumps({"hydra_rt": ours, "pytorch": peer}))
        return 0
    print(table)
    print(f"PyTorch {peer['torch']}, BLAS: {peer['blas']}")
    print(f"{'runtime':48s} {'median_ms':>10s} {'p99_ms':>10s} {'hydra-rt/peer':>14s}")
    for i, (name, t) in enumerate(rows):
        ratio = f"{ours['tick_ms']['median'] / t['median']:14.2f}" if i else f"{'-':>14s}"
        print(f"{name:48s} {t['median']:10.3f} {t['p99']:10.3f} {ratio}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
