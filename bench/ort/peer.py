"""ONNX Runtime peer for `hydra-rt bench`: the same blob exported to ONNX,
fp32 and static int8 QDQ, timed one tick at a time on 1 and 2 threads.

usage: python3 bench/ort/peer.py MODEL REFERENCE [--ticks N] [--threads 1 2]
                                 [--keep DIR] [--json]
Also reports the fp32 graph's error against the reference (PyTorch eager),
int8's error and mode agreement against fp32 on the reference ticks (which are
also int8's calibration ticks), and the QDQ fusion counts in ORT's optimized
int8 graph. Every ORT process runs after the previous one ends."""
import argparse
import json
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.dirname(os.path.dirname(HERE)), HERE]

import numpy as np  # noqa: E402
import onnx  # noqa: E402
import torch  # noqa: E402

import ort_node  # noqa: E402
from count_fused import count_fused  # noqa: E402
from exporter.blob_format import read_blob  # noqa: E402
from export_onnx import export_onnx, max_errors  # noqa: E402
from quantize_qdq import quantize_model  # noqa: E402


def build_models(model, reference, workdir):
    """fp32 and int8 ONNX files of the blob in workdir; returns their paths."""
    fp32, int8 = os.path.join(workdir, "fp32.onnx"), os.path.join(workdir, "int8.onnx")
    export_onnx(model, fp32)
    onnx.save(quantize_model(onnx.load(fp32), reference), int8)
    return fp32, int8


def accuracy(fp32, int8, reference, inputs, reset_every, workdir):
    """Max abs errors: ORT fp32 vs the reference (PyTorch eager), ORT int8 vs ORT fp32."""
    _, ref = read_blob(reference)
    want = {k[4:]: v for k, v in ref.items() if k.startswith("out.")}
    a = ort_node.outputs(fp32, inputs, reset_every, os.path.join(workdir, "fp32_out.json"))
    b = ort_node.outputs(int8, inputs, reset_every, os.path.join(workdir, "int8_out.json"))
    report = {"fp32_vs_pytorch": max_errors(a, {k: want[k] for k in a}),
              "int8_vs_fp32": max_errors(b, {k: np.reshape(a[k], want[k].shape) for k in a})}
    if "mode_logits" in a:
        report["int8_mode_agreement"] = float(np.mean(
            a["mode_logits"].argmax(1) == b["mode_logits"].argmax(1)))
    return report


def run_peer(model, reference, workdir, ticks, threads=(1, 2), warmup=10):
    fp32, int8 = build_models(model, reference, workdir)
    inputs, reset_every = ort_node.write_inputs(reference, os.path.join(workdir, "inputs"))
    result = {"onnx_bytes": {"fp32": os.path.getsize(fp32), "int8": os.path.getsize(int8)},
              "accuracy": accuracy(fp32, int8, reference, inputs, reset_every, workdir)}
    optimized = os.path.join(workdir, "int8.optimized.onnx")
    ort_node.run(int8, inputs, reset_every, optimized=optimized)
    result["int8_fused"] = count_fused(optimized)
    for label, path in (("fp32", fp32), ("int8", int8)):
        for t in threads:
            r = ort_node.run(path, inputs, reset_every, threads=t, ticks=ticks, warmup=warmup)
            result["ort"] = r["ort"]
            result[f"{label}_{t}t"] = {k: r[k] for k in ("tick_ms", "peak_rss_mb", "load_ms")}
    return result


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("reference")
    ap.add_argument("--ticks", type=int, default=100)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--keep", help="write the ONNX files here and keep them")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    reason = ort_node.missing()
    if reason:
        print(f"ort peer: {reason}", file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    if args.keep:
        os.makedirs(args.keep, exist_ok=True)
        result = run_peer(args.model, args.reference, args.keep, args.ticks, args.threads)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            result = run_peer(args.model, args.reference, tmp, args.ticks, args.threads)
    print(json.dumps(result, indent=None if args.json else 1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
