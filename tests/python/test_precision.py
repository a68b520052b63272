"""Precision per tensor group (exporter/quantize.py): the groups, the presets,
the spec, its errors, and a mixed blob through the C++ runtime."""
import os
import re
import subprocess

import numpy as np
import pytest
import torch

from exporter.blob_format import (BF16, Tensor, bf16_to_f32, read_blob, read_blob_tensors, to_bf16,
                                  write_blob)
from exporter.export import export_policy, main
from exporter.fold import policy_tensors
from exporter.quantize import (GROUPS, KIND_OPTIONS, check_precision, fast_options,
                               group_options, quantize_per_row, resolve_precision,
                               tensor_group)
from hydra_cli import HYDRA_RT as HYDRA_RT_PATH
from hydra_cli import hydra_rt, needs_hydra_rt
from models.config import ModelConfig
from models.policy import random_policy

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

torch.set_num_threads(1)


def test_every_weight_has_its_group_and_the_rest_stays_f32():
    tensors = policy_tensors(random_policy(ModelConfig.preset("authors_84")))
    groups = {n: tensor_group(n) for n in tensors}
    assert groups["encoder0.trunk.conv1.weight"] == "stem"
    assert groups["encoder0.trunk.layer3.0.downsample.weight"] == "layer3"
    assert groups["encoder0.trunk.layer4.1.conv2.weight"] == "layer4"
    assert groups["lstm.1.weight_ih"] == "lstm" and groups["lstm.1.weight_hh"] == "lstm"
    assert groups["post_lstm.weight"] == "post_lstm"
    assert groups["mode.2.weight"] == "mode" and groups["sparse.3.weight"] == "sparse"
    for name in ("encoder0.keypoints.weight", "lstm.0.bias_ih", "encoder0.trunk.conv1.bias"):
        assert groups[name] is None
    assert all(g is not None for n, g in groups.items()
               if re.search(r"\.weight(_ih|_hh)?$", n) and ".keypoints." not in n)


def test_presets_and_spec_overrides():
    tensors = policy_tensors(random_policy(ModelConfig.preset("authors_84")))
    p = resolve_precision(tensors, "int8")
    assert {p[g] for g in GROUPS if g in p and GROUPS[g] == "conv"} == {"int8"}
    assert {p[g] for g in p if GROUPS[g] == "linear"} == {"f16"}
    assert "feature" not in p  # the authors' layout has no keypoint feature Linear
    p = resolve_precision(tensors, "f32", "layer1=int8, linear=f16,mode=f32")
    assert p["layer1"] == "int8" and p["stem"] == "f32"
    assert p["lstm"] == "f16" and p["mode"] == "f32"


@pytest.mark.parametrize("spec,message", [
    ("layer9=int8", "unknown group 'layer9'"),
    ("stem=fp8", "stem (conv) takes f32 / f16 / int16 / bf16 / int8 / int7, not 'fp8'"),
    ("layer1=int16", "int16 is for stem only (its input is the camera's pixels), not layer1"),
    ("conv=int16", "int16 is for stem only (its input is the camera's pixels), not layer1"),
    ("lstm=bf16", "lstm (linear) takes f32 / f16 / int8, not 'bf16'"),
    ("feature=f16", "this policy has no 'feature' group"),
    ("lstm", "lstm (linear) takes f32 / f16 / int8, not ''")])
def test_bad_spec_is_one_line_naming_the_problem(spec, message):
    tensors = policy_tensors(random_policy(ModelConfig.preset("authors_84")))
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        resolve_precision(tensors, "f32", spec)


def test_int16_is_offered_for_the_stem_of_cameras_that_do_not_resize():
    cfg = ModelConfig.preset("authors_84")
    tensors = policy_tensors(random_policy(cfg))
    config = cfg.to_dict()
    assert group_options("stem", "avx512bf16", config) == ("f32", "int16", "bf16", "int8")
    assert group_options("layer1", "avx512bf16", config) == ("f32", "bf16", "int8")
    precision = resolve_precision(tensors, "int8", "stem=int16")
    assert precision["stem"] == "int16" and precision["layer1"] == "int8"
    check_precision(config, precision)
    config["cameras"][0]["resize"] = {"height": 84, "width": 84, "interpolation": "linear"}
    assert group_options("stem", "avx512bf16", config) == ("f32", "bf16", "int8")
    with pytest.raises(ValueError, match="stem=int16 needs each camera's own pixels"):
        check_precision(config, precision)


def test_options_table_is_the_one_place():
    assert set(GROUPS.values()) == set(KIND_OPTIONS)
    assert all(opts[0] == "f32" for opts in KIND_OPTIONS.values())


def test_conv_options_are_offered_only_where_they_beat_f32():
    # f16 convs need FP16 arithmetic, bf16 convs AVX512_BF16 or aarch64 BF16;
    # int8 convs an int8 dot product (or AVX-512); int7 convs are for AVX2
    # without one; int16 (the stem) is VPMADDWD / VPDPWSSD, x86 from AVX2.
    assert fast_options("conv", "fp16") == ("f32", "f16", "int8")
    assert fast_options("conv", "armv86") == ("f32", "f16", "bf16", "int8")
    assert fast_options("conv", "avx512bf16") == ("f32", "int16", "bf16", "int8")
    for cpu in ("avxvnni", "avx512vnni"):
        assert fast_options("conv", cpu) == ("f32", "int16", "int8")
    assert fast_options("conv", "dotprod") == ("f32", "int8")
    assert fast_options("conv", "avx2") == ("f32", "int16", "int7")  # 7-bit: VPMADDUBSW
    assert fast_options("conv", "avx512") == ("f32", "int16", "int8", "int7")
    assert fast_options("conv", "baseline") == ("f32",)
    for cpu in ("avx2", "avx512vnni", "avx512bf16", "dotprod", "baseline", "fp16", "armv86"):
        assert fast_options("linear", cpu) == KIND_OPTIONS["linear"]


def test_cli_bad_precision_exits_2(tmp_path, capsys):
    rc = main(["--preset", "low_dim", "--out", str(tmp_path / "m.hblob"),
               "--precision", "stem=int8"])
    err = capsys.readouterr().err
    assert rc == 2 and "this policy has no 'stem' group" in err and "Traceback" not in err


@needs_hydra_rt
def test_mixed_blob_loads_and_matches_within_its_loosest_bound(tmp_path):
    blob, ref = tmp_path / "m.hblob", tmp_path / "m.href"
    policy = random_policy(ModelConfig.preset("authors_84"), seed=11)
    spec = "stem=int8,layer2=int8,layer4=int8,lstm=f16,post_lstm=int8,action=f16,sparse=int8"
    export_policy(policy, blob, ref, ticks=12, seed=12, precision=spec)
    _, tensors = read_blob(blob)
    dtypes = {tensors[n].dtype for n in ("encoder0.trunk.conv1.weight",
                                         "encoder0.trunk.layer1.0.conv1.weight",
                                         "lstm.0.weight_ih")}
    assert dtypes == {np.dtype(np.int8), np.dtype(np.float32), np.dtype(np.float16)}
    r = hydra_rt("check", blob, ref, "--atol", 5e-2)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "12/12 ticks agree" in r.stdout


@needs_hydra_rt
def test_f16_convs_end_to_end_match_the_float_policy(tmp_path):
    """conv=f16: canonical half weights, f16 compute (on x86 the runtime's
    reference kernel, bitwise the aarch64 NEON one, which packs them at load). Measured on this
    fixture: action 3.1e-4, GMM means 3.2e-4; held here to 1e-3. check's default
    for f16 convs is the looser 2e-2 (authors_real's waypoint error is 1.8e-2)."""
    blob, ref = tmp_path / "m.hblob", tmp_path / "m.href"
    cfg = ModelConfig.from_json(open(os.path.join(REPO, "tests/fixtures/small_gmm.json")).read())
    export_policy(random_policy(cfg, seed=5), blob, ref, ticks=4, seed=6, precision="conv=f16")
    _, tensors = read_blob(blob)
    w = tensors["encoder1.trunk.layer2.0.conv1.weight"]  # [64 -> 128, 3x3], OIHW
    assert w.dtype == np.float16 and w.shape == (128, 64, 3, 3)
    assert tensors["lstm.0.weight_ih"].dtype == np.float32
    r = hydra_rt("check", blob, ref)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "tolerance 2.0e-02 (the documented bound of the blob's loosest precision, " \
           "f16-compute convs;" in r.stdout
    r = hydra_rt("check", blob, ref, "--atol", 1e-3)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "tolerance 1.0e-03 (--atol)" in r.stdout and "4/4 ticks agree" in r.stdout


def test_bf16_rounds_to_nearest_even_like_the_runtime():
    tie = np.float32(1 + 2.0 ** -8)
    x = np.array([1.0, tie, 1 + 3 * 2.0 ** -8, np.nextafter(tie, np.float32(2)), -0.0, 3.4e38,
                  np.nan], np.float32)
    bits = to_bf16(x).view(np.uint16)
    assert bits[:6].tolist() == [0x3F80, 0x3F80, 0x3F82, 0x3F81, 0x8000, 0x7F80]
    assert np.isnan(bf16_to_f32(to_bf16(x))[6])
    every = np.arange(0x7F80, dtype=np.uint16).view(BF16)
    assert np.array_equal(to_bf16(bf16_to_f32(every)).view(np.uint16), every.view(np.uint16))


@needs_hydra_rt
def test_bf16_convs_end_to_end_match_the_float_policy(tmp_path):
    """conv=bf16: canonical bf16 weights, bf16 compute (the AVX512_BF16 kernel
    where the CPU has it, else its emulation; --reference-kernels runs the
    emulation everywhere). Within check's default bound for bf16 convs, with
    every decision kept, by both kernel sets."""
    blob, ref = tmp_path / "m.hblob", tmp_path / "m.href"
    cfg = ModelConfig.from_json(open(os.path.join(REPO, "tests/fixtures/small_gmm.json")).read())
    policy = random_policy(cfg, seed=5)
    export_policy(policy, blob, ref, ticks=4, seed=6, precision="conv=bf16")
    _, tensors = read_blob(blob)
    w = tensors["encoder1.trunk.layer2.0.conv1.weight"]  # [64 -> 128, 3x3], OIHW
    assert w.dtype == BF16 and w.shape == (128, 64, 3, 3)
    f32 = policy_tensors(policy)["encoder1.trunk.layer2.0.conv1.weight"]
    assert np.array_equal(w.view(np.uint16), to_bf16(f32).view(np.uint16))
    assert tensors["lstm.0.weight_ih"].dtype == np.float32
    for kernels in ([], ["--reference-kernels"]):
        r = hydra_rt("check", blob, ref, *kernels)
        assert r.returncode == 0, r.stdout + r.stderr
        assert "(the documented bound of the blob's loosest precision, bf16-compute convs;" \
            in r.stdout and "4/4 ticks agree" in r.stdout


@needs_hydra_rt
def test_int16_stem_reads_the_pixels_and_keeps_f32_accuracy(tmp_path):
    """stem=int16: int16 weights, each row reaching 32767; the int16 conv of
    the frame's pixels (fast where the CPU has AVX2, the reference elsewhere
    and with --reference-kernels) within check's 1e-3 of the float policy."""
    blob, ref = tmp_path / "m.hblob", tmp_path / "m.href"
    cfg = ModelConfig.from_json(open(os.path.join(REPO, "tests/fixtures/small_gmm.json")).read())
    export_policy(random_policy(cfg, seed=5), blob, ref, ticks=4, seed=6, precision="stem=int16")
    config, tensors, _ = read_blob_tensors(blob)
    w = next(t for t in tensors if t.name == "encoder1.trunk.conv1.weight")
    peak = np.abs(w.array.astype(np.int32)).reshape(w.array.shape[0], -1).max(axis=1)
    assert w.array.dtype == np.int16 and set(peak.tolist()) == {32767}
    assert w.scales is not None and w.scales.shape == (w.array.shape[0],)
    assert next(t for t in tensors if t.name == "encoder1.trunk.layer1.0.conv1.weight"
                ).array.dtype == np.float32
    r = hydra_rt("inspect", blob)
    assert r.returncode == 0 and "conv int16 " in r.stdout, r.stdout + r.stderr
    for kernels in ([], ["--reference-kernels"]):
        r = hydra_rt("check", blob, ref, *kernels)
        assert r.returncode == 0, r.stdout + r.stderr
        assert "loosest precision, int16 stem;" in r.stdout and "4/4 ticks agree" in r.stdout


@needs_hydra_rt
def test_runtime_refuses_int16_off_a_pixel_stem(tmp_path):
    """The loader names the conv: int16 weights on a layer conv (the exporter
    refuses to write them; a hand-made blob is refused at load) or on the stem
    of a camera that resizes its frames."""
    cfg = ModelConfig.from_json(open(os.path.join(REPO, "tests/fixtures/small_gmm.json")).read())
    src = tmp_path / "m.hblob"
    export_policy(random_policy(cfg, seed=5), src, precision="stem=int16")
    config, tensors, _ = read_blob_tensors(src)
    layer = "encoder1.trunk.layer1.0.conv1.weight"
    moved = [t if t.name != layer else Tensor(t.name, *quantize_per_row(t.array, qmax=32767))
             for t in tensors]
    write_blob(tmp_path / "layer.hblob", config, moved)
    r = hydra_rt("inspect", tmp_path / "layer.hblob")
    assert r.returncode != 0
    assert f"conv '{layer[:-len('.weight')]}' has int16 weights, which need a camera's exact " \
        "pixels" in r.stderr, r.stderr
    camera = config["cameras"][0]
    camera["resize"] = {"height": camera["height"], "width": camera["width"],
                        "interpolation": "linear"}
    write_blob(tmp_path / "resized.hblob", config, tensors)
    r = hydra_rt("inspect", tmp_path / "resized.hblob")
    assert r.returncode != 0 and "conv1' has int16 weights" in r.stderr, r.stderr


@needs_hydra_rt
def test_int7_convs_run_the_avx2_direct_kernel_and_match_the_float_policy(tmp_path):
    """conv=int7: int8 storage with every |q| <= 63 (each non-zero row reaching
    63). Capped to avx2 the runtime runs them on the 7-bit direct conv (exact
    VPMADDUBSW sums), a full int8 blob on the int16 GEMM; both within the int8
    bound of the float policy, every decision kept."""
    cfg = ModelConfig.from_json(open(os.path.join(REPO, "tests/fixtures/small_gmm.json")).read())
    policy = random_policy(cfg, seed=5)
    avx2 = dict(os.environ, HYDRA_CPU="avx2")
    for option, kernel in (("int7", "conv int8 direct 7-bit (avx2)"),
                           ("int8", "conv int8 gemm (avx2)")):
        blob, ref = tmp_path / f"{option}.hblob", tmp_path / f"{option}.href"
        export_policy(policy, blob, ref, ticks=4, seed=6, precision=f"conv={option}")
        _, tensors = read_blob(blob)
        w = tensors["encoder1.trunk.layer2.0.conv1.weight"]
        peak = np.abs(w.astype(np.int16)).reshape(w.shape[0], -1).max(axis=1)
        assert w.dtype == np.int8 and set(peak.tolist()) == {63 if option == "int7" else 127}
        r = subprocess.run([HYDRA_RT_PATH, "inspect", str(blob)], capture_output=True, text=True,
                           env=avx2)
        assert r.returncode == 0 and kernel in r.stdout, r.stdout + r.stderr
        r = subprocess.run([HYDRA_RT_PATH, "check", str(blob), str(ref), "--atol", "5e-2"],
                           capture_output=True, text=True, env=avx2)
        assert r.returncode == 0 and "4/4 ticks agree" in r.stdout, r.stdout + r.stderr
