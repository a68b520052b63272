"""hydra-rt's command line: help, version, usage errors, bench's JSON."""
import json
import os
import re
import subprocess
import zlib

import pytest

from exporter.export import export_policy
from hydra_cli import HYDRA_RT, hydra_rt, needs_hydra_rt
from models.config import ModelConfig
from models.policy import random_policy

pytestmark = needs_hydra_rt
COMMANDS = ("check", "run", "inspect", "bench", "segment", "plot")


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_every_command_explains_itself_and_its_exit_codes(command, flag):
    r = hydra_rt(command, flag)
    assert r.returncode == 0 and r.stderr == ""
    assert f"Usage: hydra-rt {command}" in r.stdout
    assert "Exit codes: 0 " in r.stdout and "2 bad input or usage" in r.stdout


@pytest.mark.parametrize("args", [["-h"], ["--help"], ["help"]])
def test_top_level_help_lists_every_command(args):
    r = hydra_rt(*args)
    assert r.returncode == 0
    for command in COMMANDS:
        assert re.search(rf"^  {command} ", r.stdout, re.M), command


def test_version_is_the_project_version_and_the_blob_formats():
    cmake = open("CMakeLists.txt").read()
    version = re.search(r"project\(hydra_rt VERSION ([0-9.]+)", cmake).group(1)
    r = hydra_rt("--version")
    assert r.returncode == 0
    assert r.stdout == f"hydra-rt {version}, reads blob format versions 1..3\n"


@pytest.mark.parametrize("args,message", [
    ([], "hydra-rt: A subcommand is required"),
    (["nope"], "hydra-rt: unknown command 'nope'"),
    (["check", "m.hblob"], "hydra-rt check: REFERENCE is required"),
    (["check", "m.hblob", "m.href", "--atol", "-1"], "--atol: '-1' is below 0"),
    (["run", "m.hblob", "--observations", "e.npz"], "hydra-rt run: --out or --events is required"),
    (["run", "m.hblob", "--observations", "e.npz", "--out", "o.npz", "--scene", "s.json"],
     "--scene requires --events"),
    (["bench", "--ticks", "0"], "--ticks: Value 0 not in range"),
    (["inspect"], "hydra-rt inspect: MODEL is required"),
    (["inspect", "a", "b"], "not expected: b")])
def test_bad_usage_exits_2_with_one_line(args, message):
    r = hydra_rt(*args)
    assert r.returncode == 2 and r.stdout == ""
    assert message in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_bench_control_json_is_one_document():
    r = hydra_rt("bench", "--control", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert set(doc) == {"control"} and doc["control"]["boxes"] == 50


def test_bench_json_has_the_per_tick_samples_and_control(tmp_path):
    from test_run_command import exported
    exported(tmp_path, "small_gmm")
    r = hydra_rt("bench", tmp_path / "m.hblob", "--ticks", 7, "--warmup", 1, "--json", "--control")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)  # one document
    samples = doc["tick_ms_samples"]
    assert doc["ticks"] == len(samples) == 7 and min(samples) > 0
    assert max(samples) == pytest.approx(doc["tick_ms"]["max"], abs=1e-4)
    assert "check_us" in doc["control"]


def test_inspect_lists_inputs_outputs_checksum_and_arena(tmp_path):
    from test_run_command import exported
    exported(tmp_path, "small_gmm")
    r = hydra_rt("inspect", tmp_path / "m.hblob")
    assert r.returncode == 0, r.stderr
    out = r.stdout
    crc = int(re.search(r"CRC-32 ([0-9a-f]{8})", out).group(1), 16)
    data = (tmp_path / "m.hblob").read_bytes()
    assert crc == zlib.crc32(data[128:])  # every byte after the 128-byte header
    inputs = out[out.index("inputs:"):out.index("outputs:")]
    assert re.search(r"agentview_image\s+uint8 \[40, 40, 3\]", inputs)
    assert re.search(r"robot0_eef_pos\s+float \[3\]", inputs)
    outputs = out[out.index("outputs:"):out.index("tensors (")]
    assert re.search(r"gmm_means\s+float \[5, 7\]", outputs) and "mode_logits" not in outputs
    arena = int(re.search(r"arena (\d+) bytes", out).group(1))
    assert arena > 0 and arena % 64 == 0


def test_a_hydra_cpu_typo_is_refused_by_name(tmp_path):
    """An unknown HYDRA_CPU level would be a silent slowdown on a robot: every
    command that loads a policy refuses it (exit 2) and lists the levels."""
    blob = tmp_path / "m.hblob"
    export_policy(random_policy(ModelConfig.preset("low_dim")), blob)
    env = dict(os.environ, HYDRA_CPU="avx513")
    for args in (["inspect", blob], ["bench", blob, "--ticks", "1"], ["bench", "--peak"]):
        r = subprocess.run([HYDRA_RT] + [str(a) for a in args], env=env, capture_output=True,
                           text=True)
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        assert "HYDRA_CPU='avx513' is not a CPU level of this build; accepted: baseline" \
            in r.stderr, r.stderr
