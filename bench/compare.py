"""hydra-rt vs PyTorch on one exported model, measured in the same run.

usage: python3 bench/compare.py MODEL REFERENCE [--hydra-rt PATH] [--ticks N] [--ort] [--json]
Prints hydra-rt's per-stage table, then a ratio table (ratio = hydra-rt / peer
median tick; below 1 means hydra-rt is faster). --ort adds ONNX Runtime fp32
and int8 on 1 and 2 threads (bench/ort/peer.py; set up by bench/ort/setup.sh).
Peers run one after another."""
import argparse
import json
import os
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ORT_RUNS = ("fp32_1t", "fp32_2t", "int8_1t", "int8_2t")  # keys of bench/ort/peer.py's JSON


def ort_summary(ort):
    """ORT's version, peak RSS, int8 fusion counts and int8 accuracy, as text."""
    acc = ort["accuracy"]
    rss = ", ".join(f"{k} {ort[k]['peak_rss_mb']:.0f} MB" for k in ORT_RUNS)
    errors = ", ".join(f"{k} {v:.2g}" for k, v in acc["int8_vs_fp32"].items())
    lines = [f"ONNX Runtime {ort['ort']}; peak RSS: {rss}",
             f"ORT int8 optimized graph: {ort['int8_fused']['fused']}, float Conv/Gemm fed by "
             f"DequantizeLinear: {ort['int8_fused']['dequantize_into_float'] or 'none'}",
             f"ORT int8 vs fp32 on the reference ticks (also its calibration ticks), max abs: "
             f"{errors}"]
    if "int8_mode_agreement" in acc:
        lines[-1] += f"; same mode on {100 * acc['int8_mode_agreement']:.1f}% of ticks"
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("reference")
    ap.add_argument("--hydra-rt", default=os.path.join(REPO, "build", "hydra-rt"))
    ap.add_argument("--ticks", type=int, default=200)
    ap.add_argument("--ort", action="store_true", help="add the ONNX Runtime peer")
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
    report = {"hydra_rt": ours, "pytorch": peer}
    if args.ort:
        ort = json.loads(subprocess.run(
            [sys.executable, os.path.join(REPO, "bench", "ort", "peer.py"), args.model,
             args.reference, "--ticks", str(args.ticks), "--json"],
            check=True, stdout=subprocess.PIPE, text=True).stdout)
        report["ort"] = ort
        for key in ORT_RUNS:
            dtype, threads = key.split("_")
            rows.append((f"ONNX Runtime {dtype}, {threads[0]} thread{'s' * (threads != '1t')}",
                         ort[key]["tick_ms"]))
    if args.json:
        print(json.dumps(report))
        return 0
    print(table)
    print(f"PyTorch {peer['torch']}, BLAS: {peer['blas']}")
    if args.ort:
        print(ort_summary(report["ort"]))
    print(f"{'runtime':48s} {'median_ms':>10s} {'p99_ms':>10s} {'hydra-rt/peer':>14s}")
    for i, (name, t) in enumerate(rows):
        ratio = f"{ours['tick_ms']['median'] / t['median']:14.2f}" if i else f"{'-':>14s}"
        print(f"{name:48s} {t['median']:10.3f} {t['p99']:10.3f} {ratio}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
