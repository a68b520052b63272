"""Every blob the exporter writes says where its weights came from: the
source family, the checkpoint's name and SHA-256, the exporter's version,
the precision per group and the date; inspect prints it, the binding returns
it, re-quantizing keeps it, and a malformed record is refused by field."""
import hashlib
import json
import re

import pytest

from exporter import export
from exporter.blob_format import read_blob_file, write_blob
from exporter.provenance import exporter_version
from exporter.quantize import quantize_blob
from hydra_cli import hydra_rt, needs_hydra_rt
from models.checkpoint import save_policy_checkpoint
from models.config import ModelConfig
from models.policy import random_policy

pytestmark = needs_hydra_rt


@pytest.fixture
def checkpoint(tmp_path):
    path = tmp_path / "policy.pt"
    save_policy_checkpoint(path, random_policy(ModelConfig.preset("low_dim"), seed=3))
    return path


def test_a_checkpoint_export_records_its_source(checkpoint, tmp_path):
    blob = tmp_path / "m.hblob"
    assert export.main(["--checkpoint", str(checkpoint), "--out", str(blob),
                        "--precision", "lstm=f16"]) == 0
    p = read_blob_file(blob)[2]["provenance"]
    assert p["family"] == "hydra" and p["checkpoint"] == "policy.pt"
    assert p["checkpoint_sha256"] == hashlib.sha256(checkpoint.read_bytes()).hexdigest()
    assert p["exporter"] == exporter_version() and p["precision"]["lstm"] == "f16"
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", p["date"])
    r = hydra_rt("inspect", blob)
    assert r.returncode == 0, r.stderr
    assert (f"provenance: family hydra, checkpoint policy.pt (sha256 {p['checkpoint_sha256']}), "
            f"{p['exporter']}, {p['date']}, precision ") in r.stdout
    assert "lstm=f16" in r.stdout.split("provenance: ")[1].splitlines()[0]


def test_a_preset_has_no_checkpoint_and_requantizing_keeps_the_record(tmp_path):
    blob, q = tmp_path / "m.hblob", tmp_path / "q.hblob"
    assert export.main(["--preset", "low_dim", "--out", str(blob)]) == 0
    p = read_blob_file(blob)[2]["provenance"]
    assert p["family"] == "preset" and "checkpoint" not in p
    quantize_blob(blob, q, "f16")
    pq = read_blob_file(q)[2]["provenance"]
    assert {k: v for k, v in pq.items() if k != "precision"} == \
        {k: v for k, v in p.items() if k != "precision"}
    assert set(pq["precision"].values()) == {"f16"} and set(p["precision"].values()) == {"f32"}


@pytest.mark.parametrize("change,message", [
    (lambda p: p.update(checkpoint="x.pt", checkpoint_sha256="ABC"),
     "field 'provenance.checkpoint_sha256' must be 64 lower-case hex digits"),
    (lambda p: p.pop("date"), "field 'provenance.date' is missing"),
    (lambda p: p.update(when="now"), "'provenance.when'"),
])
def test_a_malformed_record_is_refused_by_field(tmp_path, change, message):
    blob, bad = tmp_path / "m.hblob", tmp_path / "bad.hblob"
    assert export.main(["--preset", "low_dim", "--out", str(blob)]) == 0
    config, tensors, meta, _ = read_blob_file(blob)
    change(meta["provenance"])
    write_blob(bad, config, tensors, json.loads(json.dumps(meta)))
    r = hydra_rt("inspect", bad)
    assert r.returncode == 2 and message in r.stderr, r.stderr
