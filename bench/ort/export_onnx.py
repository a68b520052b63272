"""A hydra-rt blob as a single-step ONNX graph (batch 1, explicit LSTM state).

usage: python3 bench/ort/export_onnx.py MODEL.hblob OUT.onnx [--reference REF.href]

Graph inputs are the raw tick inputs (uint8 frames [H, W, 3] at native size,
float low-dim [dim]) plus lstm_h / lstm_c, so an ORT tick covers the same work
as a hydra-rt tick, preprocessing included (see step_graph.py). With
--reference, prints the max abs error on the reference ticks of the StepGraph
module it traced and (when ORT is installed) of the ONNX graph, against PyTorch eager."""
import argparse
import os
import sys
import tempfile
import warnings

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.dirname(os.path.dirname(HERE)), HERE]

import numpy as np  # noqa: E402
import onnx  # noqa: E402
import torch  # noqa: E402

import ort_node  # noqa: E402
from exporter.blob_format import read_blob  # noqa: E402
from exporter.blob_to_torch import load_blob_policy  # noqa: E402
from exporter.reference import record  # noqa: E402
from step_graph import STATE_INPUTS, STATE_OUTPUTS, StepGraph  # noqa: E402

OPSET = 17


def export_onnx(blob, out):
    """Writes OUT; returns the StepGraph it was traced from."""
    step = StepGraph(load_blob_policy(blob))
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore", torch.jit.TracerWarning)  # shape checks become constants
        torch.onnx.export(step, step.example(), out, opset_version=OPSET,
                          input_names=step.input_names + list(STATE_INPUTS),
                          output_names=step.output_names + list(STATE_OUTPUTS),
                          do_constant_folding=True)
    ops = {n.op_type for n in onnx.load(out, load_external_data=False).graph.node}
    unwanted = ops & {"LSTM", "BatchNormalization"}
    if unwanted:
        raise RuntimeError(f"{out}: graph still holds {sorted(unwanted)}")
    return step


def step_outputs(step, inputs, reset_every):
    """The StepGraph module stepped over the ticks: {output: [T, ...]}."""
    ticks = len(next(iter(inputs.values())))
    rows, state = [], None
    with torch.no_grad():
        for t in range(ticks):
            if t % reset_every == 0:
                state = step.example()[-2:]
            args = [torch.from_numpy(np.array(inputs[n][t])) for n in step.input_names]
            values = step(*args, *state)
            state = values[-2:]
            rows.append(values[:-2])
    return {n: np.stack([r[i].numpy()[0] for r in rows]) for i, n in enumerate(step.output_names)}


def max_errors(got, want):
    """{output: max abs difference}, got reshaped to want's shape."""
    return {k: float(np.abs(np.reshape(got[k], want[k].shape) - want[k]).max()) for k in want}


def verify(blob, onnx_path, reference, step):
    """Max abs errors against PyTorch eager on the reference ticks, per checker."""
    config, ref = read_blob(reference)
    inputs = {n: ref["obs." + n] for n in config["inputs"]}
    eager = record(load_blob_policy(blob), inputs)
    eager = {k: v for k, v in eager.items() if k in step.output_names}
    stepped = step_outputs(step, inputs, config["reset_every"])
    report = {"StepGraph module": max_errors(stepped, eager)}
    reason = ort_node.missing()
    if reason:
        report["onnx graph in ORT"] = f"not checked: {reason}"
        return report
    with tempfile.TemporaryDirectory() as tmp:
        paths, reset_every = ort_node.write_inputs(reference, tmp)
        got = ort_node.outputs(onnx_path, paths, reset_every, os.path.join(tmp, "dump.json"))
    report["onnx graph in ORT"] = max_errors(got, eager)
    return report


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("out")
    ap.add_argument("--reference", help="print max abs errors on this reference's ticks")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    step = export_onnx(args.model, args.out)
    print(f"wrote {args.out}: {os.path.getsize(args.out)} bytes, inputs "
          f"{step.input_names + list(STATE_INPUTS)}")
    if args.reference:
        for checker, errors in verify(args.model, args.out, args.reference, step).items():
            if isinstance(errors, str):
                print(f"{checker}: {errors}")
            else:
                print(f"{checker} vs PyTorch eager, max abs: " +
                      ", ".join(f"{k} {v:.3g}" for k, v in errors.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
