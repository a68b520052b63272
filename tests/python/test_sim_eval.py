"""hydra-rt sim eval: a policy blob in closed loop on a simulated task, and the pipeline."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from exporter.export import export_policy
from hydra_cli import HYDRA_RT, hydra_rt, needs_hydra_rt
from models.config import CameraSpec, LowDimSpec
from models.policy import HydraPolicy
from models.train import as_bc_rnn
from sim.pipeline import REPO, model_config

pytestmark = [needs_hydra_rt, pytest.mark.skipif(
    os.path.exists(HYDRA_RT) and hydra_rt("sim", "--help").returncode != 0,
    reason="hydra-rt built without the sim (HYDRA_BUILD_SIM=OFF)")]


@pytest.fixture(scope="module")
def object_dim(tmp_path_factory):
    """The transport task's object size, read off one demo the expert writes."""
    out = tmp_path_factory.mktemp("sim_demo")
    r = hydra_rt("sim", "demos", "--task", "transport", "--demos", 1, "--seed", 0, "--out", out)
    assert r.returncode == 0, r.stderr
    demo = next(out.glob("*.npz"))
    return int(np.load(demo)["object"].shape[1])


def seeded_blob(path, cfg, seed=0):
    import torch
    torch.manual_seed(seed)
    export_policy(HydraPolicy(cfg).eval(), str(path), None, seed=seed)
    return path


@pytest.fixture(scope="module")
def blobs(tmp_path_factory, object_dim):
    tmp = tmp_path_factory.mktemp("sim_eval")
    cfg = model_config(object_dim, 16)
    return {"hydra": seeded_blob(tmp / "hydra.hblob", cfg),
            "bc_rnn": seeded_blob(tmp / "bc_rnn.hblob", as_bc_rnn(cfg)), "tmp": tmp}


def evaluate(blobs, *extra, names=("hydra", "bc_rnn")):
    tmp = blobs["tmp"]
    r = hydra_rt("sim", "eval", "--task", "transport", "--episodes", 2, "--seed", 7,
                 "--json", tmp / "summary.jsonl", *extra, *[blobs[n] for n in names])
    assert r.returncode == 0, r.stderr
    return r, [json.loads(line) for line in open(tmp / "summary.jsonl")]


def test_eval_runs_every_blob_on_the_same_seeds_and_reports(blobs):
    r, rows = evaluate(blobs, "--events", blobs["tmp"] / "ev.jsonl")
    assert "task transport: 2 episodes per blob, seeds 7..8" in r.stdout
    assert [os.path.basename(x["blob"]) for x in rows] == ["hydra.hblob", "bc_rnn.hblob"]
    for row in rows:
        assert row["episodes"] == 2 and 0 <= row["successes"] <= 2
        lo, hi = row["success_95"]
        assert 0 <= lo <= row["success_rate"] <= hi <= 1
        assert row["mean_ticks"] > 0 and row["control_ms_mean"] > 0 and row["sim_ms_mean"] > 0
        assert row["control_ms_max"] >= row["control_ms_mean"]
        assert len(row["success_seeds"]) == row["successes"]
        assert set(row["success_seeds"]) <= {7, 8}
    # BC-RNN has no mode head: every tick is dense, nothing is ever latched.
    assert rows[1]["waypoint_share"] == 0 and rows[1]["latches"] == 0
    # The events are the first blob's first episode, one line per tick, with the object.
    events = [json.loads(line) for line in open(blobs["tmp"] / "ev.jsonl")]
    assert [e["tick"] for e in events] == list(range(len(events)))
    assert all(len(e["object"]) == 3 and len(e["eef"]["position"]) == 3 for e in events)
    latched = sum(e["latched_now"] for e in events)
    assert all(e["executed"] in ("dense", "waypoint", "hold") for e in events)
    assert latched <= len(events)


def test_the_same_seeds_give_the_same_episodes(blobs):
    _, first = evaluate(blobs)
    _, again = evaluate(blobs)
    keys = ("successes", "mean_ticks", "latches", "reached", "timeouts", "waypoint_share")
    assert [[x[k] for k in keys] for x in first] == [[x[k] for k in keys] for x in again]


def test_a_perturbation_is_reported_and_changes_the_episode(blobs):
    def path(*extra):
        r, _ = evaluate(blobs, "--events", blobs["tmp"] / "ev.jsonl", *extra, names=("bc_rnn",))
        events = [json.loads(line) for line in open(blobs["tmp"] / "ev.jsonl")]
        return r, [e["eef"]["position"] for e in events], [e["object"] for e in events]

    _, eef, obj = path()
    r, noisy_eef, _ = path("--action-noise", 0.01)
    assert "perturbation: action noise 0.01 m" in r.stdout
    assert noisy_eef[0] == eef[0] and noisy_eef[5] != eef[5]
    r, _, pushed_obj = path("--push-tick", 0, "--push-velocity", "0,0.5,0")
    assert "perturbation: push (0, 0.5, 0) m/s at tick 0" in r.stdout
    assert pushed_obj[0] == obj[0] and pushed_obj[5][1] > obj[5][1] + 0.005


def test_an_unstable_episode_fails_and_is_counted(blobs):
    """A push far past MuJoCo's mjMAXVAL makes it reset its state: each episode ends there,
    a failure, counted and named; the same episodes unpushed are sound."""
    r, rows = evaluate(blobs, "--push-tick", 0, "--push-velocity", "1e12,0,0", names=("bc_rnn",))
    assert rows[0]["unstable_episodes"] == 2 and rows[0]["successes"] == 0
    assert rows[0]["mean_ticks"] == 1  # ended on the tick it happened
    assert r.stdout.count("unstable: seed ") == 2 and "MuJoCo mjWARN_BADQ" in r.stdout
    _, rows = evaluate(blobs, names=("bc_rnn",))
    assert rows[0]["unstable_episodes"] == 0 and rows[0]["mujoco_version"]


def test_a_camera_policy_is_refused_naming_the_camera(object_dim, tmp_path):
    cfg = model_config(object_dim, 16)
    cfg.cameras = [CameraSpec("agentview_image", 64, 64, 64, 64)]
    cfg.feature_order = cfg.feature_order + ["agentview_image"]
    cfg.num_keypoints = 8
    blob = seeded_blob(tmp_path / "cam.hblob", cfg.validate())
    r = hydra_rt("sim", "eval", "--task", "transport", "--episodes", 1, blob)
    assert r.returncode == 2 and "camera 'agentview_image'" in r.stderr, r.stderr
    assert r.stderr.count("\n") == 1


def test_a_wrong_object_size_or_unknown_input_is_refused_naming_it(object_dim, tmp_path):
    cfg = model_config(object_dim + 1, 16)
    cfg.low_dim.append(LowDimSpec("joint_pos", 7))
    cfg.feature_order.append("joint_pos")
    blob = seeded_blob(tmp_path / "bad.hblob", cfg.validate())
    r = hydra_rt("sim", "eval", "--task", "transport", "--episodes", 1, blob)
    assert r.returncode == 2, r.stderr
    assert "'object' of size" in r.stderr and "'joint_pos'" in r.stderr


def test_an_unknown_task_or_missing_blob_exits_2(blobs, tmp_path):
    r = hydra_rt("sim", "eval", "--task", "juggle", blobs["hydra"])
    assert r.returncode == 2 and "juggle" in r.stderr
    r = hydra_rt("sim", "eval", "--task", "transport", tmp_path / "none.hblob")
    assert r.returncode == 2 and "none.hblob" in r.stderr


def test_the_small_pipeline_runs_demos_to_table(tmp_path):
    """The README's pipeline at CI size: it runs and reports (no success rate is asserted)."""
    work, results = tmp_path / "work", tmp_path / "results"
    r = subprocess.run([sys.executable, "-m", "sim.pipeline", "--small", "--work", str(work),
                        "--results", str(results), "--docs", str(tmp_path / "docs")],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = [json.loads(line) for line in open(results / "results.jsonl")]
    combos = {(x["task"], x["policy"], x["precision"], x["condition"], x["training_seed"])
              for x in rows}
    # 2 tasks x 2 seeds x (3 policies x 3 precisions x 3 conditions + HYDRA's 3 without check)
    assert len(combos) == len(rows) == 2 * 2 * (3 * 3 * 3 + 3)
    assert {x["policy"] for x in rows} == {"hydra", "bc_rnn", "bc_rnn_gmm"}
    assert {x["condition"] for x in rows if x["policy"] == "hydra"} == \
        {"nominal", "action noise", "push", "no check"}
    assert {x["training_seed"] for x in rows} == {0, 1}
    for x in rows:
        assert x["episodes"] == 2 and 0 <= x["successes"] <= 2
        assert x["success_rate"] == x["successes"] / 2 and x["unstable_episodes"] >= 0
        assert x["lr"] in (1e-3, 3e-3) and x["hidden"] == 16 and x["steps"] in (15, 30)
    # One choice per task and policy, the same for both seeds.
    assert len({(x["task"], x["policy"], x["lr"], x["steps"]) for x in rows}) == 2 * 3
    assert "| transport | hydra | fp32 | no check | 1 |" in r.stdout
    assert "| insert | bc_rnn_gmm | int8 | push | pooled |" in r.stdout
    versions = json.load(open(results / "versions.json"))
    assert versions["torch"] and versions["mujoco"] and set(versions["tuning"]) == \
        {"transport", "insert"}
    # Every training run's log: 2 tuning runs and 1 more seed per policy and task.
    assert len(list((results / "logs").glob("*/*/*/train.log"))) == 2 * 3 * 3
    assert len(list((results / "logs").glob("*/*/*/losses.csv"))) == 2 * 3 * 3
    for task in ("transport", "insert"):
        assert (tmp_path / "docs" / f"closed_loop_{task}.png").stat().st_size > 10000
    # Every fp32 blob (3 policies x 2 seeds x 2 tasks) passed its parity check against PyTorch.
    assert r.stdout.count(" fp32: 24 ticks: PASS") == 12


def test_a_failing_training_job_stops_the_others_and_is_named(tmp_path):
    from sim.pipeline import run_parallel
    sleeper = [sys.executable, "-c", "import time; print('started', flush=True); time.sleep(60)"]
    failing = [sys.executable, "-c", "import sys; print('bad data'); sys.exit(3)"]
    with pytest.raises(RuntimeError, match=r"(?s)broken exited 3:.*bad data"):
        run_parallel([("broken", failing, tmp_path / "a.log"),
                      ("slow", sleeper, tmp_path / "b.log"), ("never", sleeper, tmp_path / "c.log")])
    assert not (tmp_path / "c.log").exists()  # not started after the failure
