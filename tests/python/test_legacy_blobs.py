"""Blobs of format 1 and 2 (the runtime's old kernel layouts) keep loading,
keep passing check, and give bitwise the outputs of the same policy exported
as format 3 (canonical layouts, packed at load)."""
import os

import numpy as np
import pytest

from exporter.blob_format import read_blob, read_blob_file
from exporter.export import export_policy
from exporter.legacy_layout import read_canonical
from exporter.quantize import quantize_blob
from hydra_cli import hydra_rt, needs_hydra_rt
from legacy_blobs import write_old_blob
from models.config import ModelConfig
from models.policy import random_policy

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIXTURES = os.path.join(REPO, "tests", "fixtures")
KEPT = ("tiny_f32_v1", "tiny_int8_v1", "tiny_auto_v2")


def small_two_camera():
    path = os.path.join(FIXTURES, "small_two_camera.json")
    return random_policy(ModelConfig.from_json(open(path).read()), seed=3)


def outputs(blob, ref, tmp_path, tag):
    """`hydra-rt run` over the reference's inputs: {output: array}."""
    _, t = read_blob(ref)
    episode, out = tmp_path / f"{tag}.npz", tmp_path / f"{tag}.out.npz"
    np.savez(episode, **{"obs/" + k[4:]: v for k, v in t.items() if k.startswith("obs.")})
    r = hydra_rt("run", blob, "--observations", episode, "--out", out)
    assert r.returncode == 0, r.stderr
    return dict(np.load(out))


@needs_hydra_rt
@pytest.mark.parametrize("name", KEPT)
def test_kept_old_blobs_pass_check(name):
    blob = os.path.join(FIXTURES, "legacy", name + ".hblob")
    assert read_blob_file(blob)[3] == int(name[-1])
    r = hydra_rt("check", blob, blob[:-5] + "href")
    assert r.returncode == 0, r.stdout + r.stderr
    if name.endswith("v2"):
        assert "accuracy table (exporter gate, episode" in r.stdout


@needs_hydra_rt
@pytest.mark.parametrize("version,dtype,precision", [(1, "f32", ""), (2, "f32", ""),
                                                     (1, "int8", "linear=int8"), (1, "f16", "conv=f16")])
def test_old_camera_blobs_equal_their_format_3_export_bitwise(tmp_path, version, dtype, precision):
    policy = small_two_camera()
    old, new, ref = tmp_path / "old.hblob", tmp_path / "new.hblob", tmp_path / "m.href"
    write_old_blob(policy, old, version=version, dtype=dtype, precision=precision)
    export_policy(policy, new, ref, ticks=4, seed=5, dtype=dtype, precision=precision)
    assert read_blob_file(old)[3] == version and read_blob_file(new)[3] == 3
    r = hydra_rt("check", old, ref)
    assert r.returncode == 0, r.stdout + r.stderr
    a, b = outputs(old, ref, tmp_path, "old"), outputs(new, ref, tmp_path, "new")
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k].view(np.uint32), b[k].view(np.uint32), err_msg=k)
    r = hydra_rt("inspect", old)
    assert r.returncode == 0 and "blob version %d" % version in r.stdout, r.stderr


def test_python_reads_old_blobs_as_canonical(tmp_path):
    policy = small_two_camera()
    old, new = tmp_path / "old.hblob", tmp_path / "new.hblob"
    write_old_blob(policy, old)
    export_policy(policy, new)
    _, converted, _ = read_canonical(old)
    _, canonical, _ = read_canonical(new)
    assert sorted(t.name for t in converted) == sorted(t.name for t in canonical)
    by_name = {t.name: t.array for t in canonical}
    for t in converted:
        if t.name.endswith("bias_hh"):  # the old sum sits in bias_ih, zeros here
            continue
        if t.name.endswith("bias_ih"):
            want = (by_name[t.name].astype(np.float64)
                    + by_name[t.name[:-3] + "_hh"].astype(np.float64)).astype(np.float32)
            np.testing.assert_array_equal(t.array, want)
            continue
        np.testing.assert_array_equal(t.array, by_name[t.name], err_msg=t.name)
    # Quantizing an old f32 blob writes a format 3 one.
    quantize_blob(old, tmp_path / "q.hblob", "int8")
    assert read_blob_file(tmp_path / "q.hblob")[3] == 3
