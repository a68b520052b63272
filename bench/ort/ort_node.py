"""Driving ort_bench.js (ONNX Runtime in Node) from Python."""
import json
import os
import shutil
import subprocess

import numpy as np

from exporter.blob_format import read_blob

HERE = os.path.dirname(os.path.abspath(__file__))
RUNNER = os.path.join(HERE, "ort_bench.js")
PACKAGE = os.path.join(HERE, "node_modules", "onnxruntime-node")


def missing():
    """Why ORT via Node cannot run here (None when it can)."""
    if shutil.which("node") is None:
        return "node is not installed (run bench/ort/setup.sh)"
    if not os.path.isdir(PACKAGE):
        return f"{PACKAGE} is not installed (run bench/ort/setup.sh)"
    return None


def write_inputs(reference, out_dir):
    """The reference's recorded ticks as out_dir/<input>.npy; returns (paths, reset_every)."""
    config, ref = read_blob(reference)
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for name in config["inputs"]:
        a = np.ascontiguousarray(ref["obs." + name])
        a = a if a.dtype == np.uint8 else a.astype(np.float32)
        paths.append(os.path.join(out_dir, name + ".npy"))
        np.save(paths[-1], a)
    return paths, config["reset_every"]


def run(model, inputs, reset_every, threads=1, ticks=0, warmup=0, optimized=None, dump=None,
        ranges=None):
    """One ort_bench.js process; returns its JSON report."""
    cmd = ["node", RUNNER, str(model), *map(str, inputs), "--threads", str(threads),
           "--ticks", str(ticks), "--warmup", str(warmup), "--reset-every", str(reset_every)]
    for flag, value in (("--optimized", optimized), ("--dump", dump), ("--ranges", ranges)):
        if value is not None:
            cmd += [flag, str(value)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def outputs(model, inputs, reset_every, dump_path):
    """Every non-state output over one pass of the recorded ticks: {name: [T, ...]}."""
    run(model, inputs, reset_every, dump=dump_path)
    with open(dump_path) as f:
        return {k: np.array(v, dtype=np.float32) for k, v in json.load(f).items()}
