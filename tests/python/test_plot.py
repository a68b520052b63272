"""hydra-rt plot: a `run --events` replay drawn as a PNG."""
import json

import matplotlib.image
import numpy as np
import pytest

from hydra_cli import hydra_rt, needs_hydra_rt
from test_run_command import replay

pytestmark = needs_hydra_rt


@pytest.fixture(scope="module")
def events(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("plot")
    r, _, *_ = replay(tmp)
    assert r.returncode == 0, r.stderr
    return tmp / "ev.jsonl"


def test_plot_writes_a_png_of_the_asked_size(events, tmp_path):
    r = hydra_rt("plot", events, "--out", tmp_path / "ep.png", "--width", 900, "--height", 700)
    assert r.returncode == 0, r.stderr
    assert "40 ticks, 5 latches, 5 releases, 13 rejected latches" in r.stdout
    img = matplotlib.image.imread(tmp_path / "ep.png")
    assert img.shape[:2] == (700, 900)
    # The mode colours are drawn: tab:blue (sparse) and tab:orange (dense) pixels.
    rgb = np.round(img[..., :3] * 255).astype(int)
    for colour in ((31, 119, 180), (255, 127, 14)):
        assert (np.abs(rgb - colour).sum(-1) == 0).sum() > 1000, colour


def event_lines(events):
    return [json.loads(line) for line in open(events)]


def test_plot_draws_the_object_path_when_events_have_one(events, tmp_path):
    lines = event_lines(events)
    with_object = tmp_path / "sim.jsonl"
    with_object.write_text("".join(json.dumps(dict(e, object=[0.3 + 0.005 * i, -0.2, 0.05])) + "\n"
                                   for i, e in enumerate(lines)))
    r = hydra_rt("plot", with_object, "--out", tmp_path / "ep.png")
    assert r.returncode == 0, r.stderr
    rgb = np.round(matplotlib.image.imread(tmp_path / "ep.png")[..., :3] * 255).astype(int)
    object_colour = (140, 86, 75)  # tab:brown
    assert (np.abs(rgb - object_colour).sum(-1) == 0).sum() > 200
    r = hydra_rt("plot", events, "--out", tmp_path / "plain.png")
    rgb = np.round(matplotlib.image.imread(tmp_path / "plain.png")[..., :3] * 255).astype(int)
    assert (np.abs(rgb - object_colour).sum(-1) == 0).sum() < 200  # only the legend's star


@pytest.mark.parametrize("edit,message", [
    (lambda lines: ["{not json"], ":1: bad JSON"),
    (lambda lines: lines[:1] + lines[:1], ":2: ticks must count up"),
    (lambda lines: [{k: v for k, v in lines[0].items() if k != "eef"}],
     ":1: \"eef\": needs {\"position\": [x, y, z], ...}"),
    (lambda lines: [dict(lines[0], policy_mode="maybe")], "\"policy_mode\" must be"),
    (lambda lines: [dict(lines[0], object=[1, 2])], ":1: \"object\": needs [x, y, z]"),
    (lambda lines: [], "no events")])
def test_a_malformed_events_file_exits_2_with_one_line(events, tmp_path, edit, message):
    bad = tmp_path / "bad.jsonl"
    bad.write_text("".join((x if isinstance(x, str) else json.dumps(x)) + "\n"
                           for x in edit(event_lines(events))))
    r = hydra_rt("plot", bad, "--out", tmp_path / "ep.png")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith(f"plot: {bad}") and message in r.stderr, r.stderr
    assert r.stderr.count("\n") == 1
    assert not (tmp_path / "ep.png").exists()


def test_a_missing_events_file_exits_2(tmp_path):
    r = hydra_rt("plot", tmp_path / "none.jsonl", "--out", tmp_path / "ep.png")
    assert r.returncode == 2 and "none.jsonl" in r.stderr and r.stderr.count("\n") == 1
