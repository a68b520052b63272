"""hydra_rt.LiveLoop.record (hydra/episode_recorder.h): a live episode with
holds and frames in other encodings is recorded as obs/<input> npz (zip64)
plus event lines; `hydra-rt run --events` on the recording writes the same
lines byte for byte, `hydra-rt plot` draws them and the exporter's
observation loader (what exporter.gate --observations reads) takes the npz."""
import os

import numpy as np
import pytest

from exporter.observations import load_observations
from exporter.reference import random_inputs
from hydra_cli import hydra_rt as hydra_rt_cli, needs_hydra_rt
from hydra_binding import REPO, export_fixture, hydra_rt


SCENE = os.path.join(REPO, "tests/c/wall_scene.json")
TICKS = 14


class Clock:
    def __init__(self):
        self.now = 10.0

    def __call__(self):
        return self.now


@needs_hydra_rt
def test_a_recording_replays_bitwise(tmp_path):
    cfg, blob = export_fixture(tmp_path, "small_two_camera")
    inputs = random_inputs(cfg, TICKS, seed=5)
    inputs["ee_orientation"] = np.tile(np.float32([0, 0, 0, 1]), (TICKS, 1))
    clock = Clock()
    loop = hydra_rt.LiveLoop(blob, scene=hydra_rt.Scene.load(SCENE), margin=0.01,
                             timeout_s=0.5, clock=clock)
    loop.record(str(tmp_path / "ep.npz"), str(tmp_path / "ev.jsonl"))
    committed = []
    for t in range(TICKS):
        for name, values in inputs.items():
            frame = values[t]
            if name == "image" and t % 2:  # this camera's frames are rgb: send some as bgra8
                frame = (np.concatenate([frame[..., ::-1], np.full((48, 64, 1), 9, np.uint8)], -1),
                         "bgra8")
            loop.set(name, frame, clock.now)
        if t % 5 == 4:
            clock.now += 1.0  # everything stale: a hold, not recorded
            assert loop.tick()["hold"] == "stale"
            for name, values in inputs.items():
                loop.set(name, values[t], clock.now)
        r = loop.tick()
        assert r["hold"] == "none", r["hold_detail"]
        committed.append(t)
        clock.now += 0.1
    loop.stop_recording()

    ep = np.load(tmp_path / "ep.npz")
    assert sorted(ep.files) == sorted("obs/" + k for k in inputs)
    for k, v in inputs.items():
        assert ep["obs/" + k].dtype == v.dtype and ep["obs/" + k].tobytes() == v[committed].tobytes(), k

    run = hydra_rt_cli("run", blob, "--observations", tmp_path / "ep.npz", "--scene", SCENE,
                       "--margin", "0.01", "--timeout", "0.5", "--events", tmp_path / "run.jsonl")
    assert run.returncode == 0, run.stderr
    recorded = (tmp_path / "ev.jsonl").read_bytes()
    assert len(recorded.splitlines()) == TICKS
    assert (tmp_path / "run.jsonl").read_bytes() == recorded
    plot = hydra_rt_cli("plot", tmp_path / "ev.jsonl", "--out", tmp_path / "ep.png")
    assert plot.returncode == 0, plot.stderr
    obs = load_observations(str(tmp_path / "ep.npz"), cfg)
    assert obs["image"].shape == (TICKS, 48, 64, 3)


def test_recording_twice_or_stopping_idle_raises(tmp_path):
    _, blob = export_fixture(tmp_path, "small_two_camera")
    loop = hydra_rt.LiveLoop(blob)
    with pytest.raises(hydra_rt.Error, match="not recording"):
        loop.stop_recording()
    with pytest.raises(hydra_rt.Error, match="cannot write /nonexistent/ev.jsonl"):
        loop.record(str(tmp_path / "ep.npz"), "/nonexistent/ev.jsonl")
    loop.record(str(tmp_path / "ep.npz"), str(tmp_path / "ev.jsonl"))
    with pytest.raises(hydra_rt.Error, match="already recording"):
        loop.record(str(tmp_path / "ep.npz"), str(tmp_path / "ev.jsonl"))
    loop.stop_recording()
    assert np.load(tmp_path / "ep.npz")["obs/image"].shape == (0, 48, 64, 3)
