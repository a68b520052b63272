"""--camera-size: the exporter records a resize of the robot's frames to the
model's size (models/config.py CameraSpec.resize); the PyTorch policy and the
runtime resize alike (hydra-rt check at the fp32 bound), for an area
downscale and a bilinear one; bad sizes are refused by name."""
import json
import subprocess
import sys

import pytest

from exporter.blob_format import read_blob
from hydra_cli import hydra_rt, needs_hydra_rt

CONFIG = "tests/fixtures/small_two_camera.json"  # cameras 48x64, crop 40x56


def export(tmp_path, *extra):
    return subprocess.run([sys.executable, "-m", "exporter.export", "--config", CONFIG,
                           "--out", tmp_path / "m.hblob", "--reference", tmp_path / "m.href",
                           *extra], capture_output=True, text=True)


@needs_hydra_rt
def test_resized_cameras_match_pytorch(tmp_path):
    r = export(tmp_path, "--camera-size", "image=96x128:area,ego_image=61x83")
    assert r.returncode == 0, r.stderr
    config = read_blob(tmp_path / "m.hblob")[0]
    cams = {c["name"]: c for c in config["cameras"]}
    assert (cams["image"]["height"], cams["image"]["width"]) == (96, 128)
    assert cams["image"]["resize"] == {"height": 48, "width": 64, "interpolation": "area"}
    assert cams["ego_image"]["resize"] == {"height": 48, "width": 64, "interpolation": "linear"}
    check = hydra_rt("check", tmp_path / "m.hblob", tmp_path / "m.href")
    assert check.returncode == 0, check.stdout + check.stderr
    assert "24 ticks: PASS" in check.stdout
    info = hydra_rt("inspect", tmp_path / "m.hblob")
    assert "camera image: 96x128, resized (area) to 48x64, crop 40x56" in info.stdout, info.stdout


def test_bad_camera_sizes_are_refused(tmp_path):
    r = export(tmp_path, "--camera-size", "image=100x128:area")
    assert r.returncode == 2
    assert "camera image: 'area' needs an integer downscale, but 100x128 -> 48x64" in r.stderr
    r = export(tmp_path, "--camera-size", "nope=96x128")
    assert r.returncode == 2 and "--camera-size: no camera 'nope'" in r.stderr
    r = export(tmp_path, "--camera-size", "image=96")
    assert r.returncode == 2 and "expected NAME=HxW[:linear|area]" in r.stderr
