"""Import a checkpoint through the exporter CLI and replay it in hydra-rt."""
import re

from exporter.export import main as export_main
from hydra_cli import hydra_rt


def export_and_check(tmp_path, *source_args):
    """Runs `exporter.export <source_args> --out --reference`, then `hydra-rt check`.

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
