"""Import a checkpoint through the exporter CLI and replay it in hydra-rt."""
import re

import numpy as np

from exporter.blob_format import read_blob
from exporter.export import main as export_main
from hydra_cli import hydra_rt


def export_and_check(tmp_path, *source_args):
    """Runs `exporter.export <source_args> --out --reference` (12 random ticks unless
    source_args give --observations), then `hydra-rt check`.

    Returns (blob, reference, {output: max_abs_err}, check stdout)."""
    blob, ref = tmp_path / "m.hblob", tmp_path / "m.href"
    assert export_main([*map(str, source_args), "--out", str(blob), "--reference", str(ref),
                        "--ticks", "12", "--seed", "3"]) == 0
    r = hydra_rt("check", blob, ref)
    assert r.returncode == 0, r.stdout + r.stderr
    errors = {m.group(1): float(m.group(2))
              for m in re.finditer(r"^(\w+)\s+([0-9.e+-]+)\s", r.stdout, re.M)}
    assert "12 ticks: PASS" in r.stdout, r.stdout
    return blob, ref, errors, r.stdout


def run_reference_episode(tmp_path, blob, ref):
    """`hydra-rt run` over the reference's own inputs: (its outputs, PyTorch's outputs)."""
    _, tensors = read_blob(ref)
    np.savez(tmp_path / "ep.npz", **{"obs/" + k[4:]: v for k, v in tensors.items()
                                     if k.startswith("obs.")})
    r = hydra_rt("run", blob, "--observations", tmp_path / "ep.npz", "--out", tmp_path / "o.npz")
    assert r.returncode == 0, r.stderr
    with np.load(tmp_path / "o.npz") as got:
        ours = {k: got[k] for k in got.files}
    return ours, {k[4:]: v for k, v in tensors.items() if k.startswith("out.")}
