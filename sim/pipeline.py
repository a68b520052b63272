"""HYDRA vs BC-RNN (deterministic and GMM head) in closed loop, end to end:
demos -> tuning on validation loss -> training seeds -> export -> evaluation.

    /usr/bin/python3 -m sim.pipeline [--small] [--work DIR] [--results DIR]
        [--tasks transport,insert] [--demos N] [--steps N] [--episodes N] [--seeds 0,1,2] [--tune-lr 1e-3,3e-4]
        [--tune-hidden 128] [--docs DIR]

Per task:
  1. `hydra-rt sim demos`: the scripted expert's click-labelled demos (seeds 0..),
     then models.datasets.convert -> robomimic HDF5 with mask/train, mask/valid;
  2. tuning, the same budget for every policy (hydra, bc_rnn, bc_rnn_gmm): one run
     per (learning rate, width) of the grid on the first training seed, the
     validation loss (mask/valid) at every checkpoint; the (rate, width, steps)
     with the lowest one wins. The evaluation seeds play no part in it;
  3. the other training seeds with the winner's rate and width, for its steps
     (the first seed's run is the winner's own);
  4. every run's checkpoint at the chosen step exported fp32 (with a parity
     reference, `hydra-rt check`ed), f16 (LSTM and heads) and int8 (every LSTM
     and head matrix, per channel);
  5. `hydra-rt sim eval` of every blob on the same held-out seeds: nominal,
     action noise, the object pushed early, and HYDRA with its segment check off
     ("no check"). An episode the physics turned unstable (MuJoCo reset its
     state) is a failure and counted.
Writes, in RESULTS (default WORK): results.jsonl, one row per task x policy x
precision x condition x training seed (fields task, policy, precision,
condition, training_seed, episodes, successes, success_rate, unstable_episodes,
the episode statistics of `hydra-rt sim eval --json`, the tuned lr / hidden /
steps); results.md, the table per seed and pooled over the seeds; versions.json
(torch, numpy, MuJoCo, Python, the commit, the tuning and the times); logs/,
every training's log and losses.csv. Every training run has its own work
directory WORK/<task>/<policy>/<run>; with --docs, one episode picture per task.
--small is the CI size: it checks that all of it runs and reports, not a success rate.
"""
import argparse
import csv
import itertools
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import time

from exporter.runtime_cli import hydra_rt_path
from models.config import LowDimSpec, ModelConfig

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EVAL_SEED = 1000000  # held out: demos use seeds 0..demos-1
POLICIES = ("hydra", "bc_rnn", "bc_rnn_gmm")
SIZES = {  # demos, train steps (checkpoint every), batch, eval episodes, seeds, tuning grid
    "small": dict(demos=6, steps=30, checkpoint_every=15, batch=4, episodes=2, seeds=(0, 1),
                  tune_lr=(1e-3, 3e-3), tune_hidden=(16,)),
    "full": dict(demos=200, steps=20000, checkpoint_every=2000, batch=16, episodes=50,
                 seeds=(0, 1, 2), tune_lr=(1e-3, 3e-4), tune_hidden=(128,)),
}
PRECISIONS = (("fp32", dict(dtype="f32")), ("f16", dict(dtype="f16")),
              ("int8", dict(dtype="int8", precision="linear=int8")))
PARALLEL = 2  # training processes at once, one torch thread each (the machine has 2 cores)


def log(msg):
    print(msg, flush=True)


def run(cmd, capture=False):
    """Runs cmd; a failure raises with its output, so the pipeline stops naming the step."""
    r = subprocess.run([str(c) for c in cmd], cwd=REPO, text=True,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {r.returncode}:\n{r.stdout}")
    return r.stdout if capture else None


def run_parallel(jobs):
    """jobs: [(name, cmd, log path)], PARALLEL at a time with one torch thread each;
    a failure stops the others and raises with the end of its log."""
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    pending, running = list(jobs), []
    try:
        while pending or running:
            while pending and len(running) < PARALLEL:
                name, cmd, path = pending.pop(0)
                f = open(path, "w")
                running.append((name, f, subprocess.Popen(
                    [str(c) for c in cmd], cwd=REPO, env=env, text=True, stdout=f,
                    stderr=subprocess.STDOUT)))
            name, f, p = running[0]
            p.wait()
            running.pop(0)
            f.close()
            text = open(f.name).read()
            if p.returncode != 0:
                raise RuntimeError(f"{name} exited {p.returncode}:\n{text[-3000:]}")
            log(f"  {name}: " + text.strip().splitlines()[-1])
    finally:
        for _, f, p in running:
            p.kill()
            p.wait()
            f.close()


def model_config(object_dim, hidden, policy="hydra"):
    """The low-dim layout of `policy`: HYDRA, BC-RNN (no mode head, no SparseNet), or
    BC-RNN with robomimic's 5-mode GMM action head (its default for multimodal demos)."""
    low = [LowDimSpec("ee_position", 3), LowDimSpec("ee_orientation", 4),
           LowDimSpec("gripper_pos", 1), LowDimSpec("object", object_dim)]
    hydra = policy == "hydra"
    return ModelConfig(
        cameras=[], low_dim=low, feature_order=[d.name for d in low], lstm_layers=2,
        lstm_hidden=hidden, post_lstm_dim=hidden, action_dim=7, action_hidden=[hidden, hidden],
        action_head="gmm" if policy == "bc_rnn_gmm" else "deterministic", gmm_modes=5,
        mode_hidden=[hidden, hidden] if hydra else None,
        sparse_hidden=[hidden, hidden, hidden] if hydra else None).validate()


def object_dim(npz_dir):
    import numpy as np
    first = sorted(f for f in os.listdir(npz_dir) if f.endswith(".npz"))[0]
    with np.load(os.path.join(npz_dir, first)) as z:
        return int(z["object"].shape[1])


def make_demos(hydra_rt, task, n, work):
    npz, hdf5 = os.path.join(work, "demos"), os.path.join(work, "demos.hdf5")
    out = run([hydra_rt, "sim", "demos", "--task", task, "--demos", n, "--seed", 0, "--out", npz],
              capture=True)
    log("  " + out.strip().replace("\n", "\n  "))
    run([sys.executable, "-m", "models.datasets.convert", npz, hdf5, "--valid-fraction", 0.1])
    return npz, hdf5


def train_job(hdf5, config, out, size, lr, seed, steps, every):
    """(name, models.train command, log path) of one run in its own directory `out`."""
    os.makedirs(out, exist_ok=True)
    cmd = [sys.executable, "-m", "models.train", "--data", hdf5, "--filter-key", "train",
           "--valid-key", "valid", "--config", config, "--out", out, "--steps", steps,
           "--checkpoint-every", every, "--batch-size", size["batch"], "--lr", lr,
           "--seed", seed, "--controller", "real", "--log-every", max(1, steps // 10),
           "--no-export"]
    return os.path.relpath(out, os.path.dirname(os.path.dirname(out))), cmd, \
        os.path.join(out, "train.log")


def validation_losses(run_dir):
    """[(step, validation total)] at every checkpoint of a run (losses.csv)."""
    with open(os.path.join(run_dir, "losses.csv")) as f:
        return [(int(r["step"]), float(r["valid_total"])) for r in csv.DictReader(f)
                if r.get("valid_total")]


def write_config(work, policy, dim, hidden):
    path = os.path.join(work, policy, f"model_w{hidden}.json")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(model_config(dim, hidden, policy).to_json())
    return path


def tune_and_train(hdf5, dim, size, work):
    """Every policy's tuning grid on the first seed, then its other seeds with the winner.
    Returns {policy: {"choice": {lr, hidden, steps, valid_loss}, "runs": {seed: dir}}}."""
    seeds, every = size["seeds"], size["checkpoint_every"]
    grid = list(itertools.product(size["tune_lr"], size["tune_hidden"]))
    candidates, jobs = {}, []
    for policy in POLICIES:
        for lr, hidden in grid:
            out = os.path.join(work, policy, f"tune_lr{lr:g}_w{hidden}_seed{seeds[0]}")
            candidates.setdefault(policy, []).append((lr, hidden, out))
            jobs.append(train_job(hdf5, write_config(work, policy, dim, hidden), out, size, lr,
                                  seeds[0], size["steps"], every))
    log(f"  tuning: {len(grid)} (lr, width) runs per policy on training seed {seeds[0]}, "
        f"validation loss every {every} steps")
    run_parallel(jobs)
    result, jobs = {}, []
    for policy in POLICIES:
        best = min(((loss, step, lr, hidden, out) for lr, hidden, out in candidates[policy]
                    for step, loss in validation_losses(out)), key=lambda c: c[0])
        loss, step, lr, hidden, out = best
        choice = dict(lr=lr, hidden=hidden, steps=step, valid_loss=loss)
        log(f"  {policy}: lr {lr:g}, width {hidden}, {step} steps (validation loss {loss:.4g})")
        runs = {seeds[0]: out}
        for seed in seeds[1:]:
            runs[seed] = os.path.join(work, policy, f"seed{seed}")
            jobs.append(train_job(hdf5, write_config(work, policy, dim, hidden), runs[seed], size,
                                  lr, seed, step, step))
        result[policy] = dict(choice=choice, runs=runs)
    if jobs:
        log(f"  training seeds {', '.join(map(str, seeds[1:]))} with the chosen settings")
        run_parallel(jobs)
    return result


def export_all(hydra_rt, run_dir, step, label):
    """{precision: blob} of a run's checkpoint at `step`; fp32 with a parity reference, checked."""
    from exporter.export import export_policy
    from models.checkpoint import read_policy_checkpoint
    ckpt = os.path.join(run_dir, f"checkpoint_{step}.pt")
    policy, _ = read_policy_checkpoint(ckpt)
    blobs = {}
    for name, kw in PRECISIONS:
        blobs[name] = os.path.join(run_dir, f"{label.replace(' ', '_')}_{name}.hblob")
        reference = os.path.join(run_dir, "policy.href") if name == "fp32" else None
        export_policy(policy, blobs[name], reference, origin=("hydra", ckpt), **kw)
    check = run([hydra_rt, "check", blobs["fp32"], os.path.join(run_dir, "policy.href")],
                capture=True)
    log(f"  check {label} fp32: " + check.strip().splitlines()[-1])
    return blobs


CONDITIONS = (("nominal", POLICIES), ("action noise", POLICIES), ("push", POLICIES),
              ("no check", ("hydra",)))


def condition_args(condition, a):
    return {"nominal": [], "no check": ["--no-check"],
            "action noise": ["--action-noise", a.action_noise],
            "push": ["--push-tick", a.push_tick, "--push-velocity", a.push_velocity]}[condition]


def evaluate(hydra_rt, task, blobs, episodes, work, condition, extra):
    """`hydra-rt sim eval` of every blob ((policy, precision, seed), path) on the same seeds;
    returns its JSON summaries labelled."""
    summary = os.path.join(work, f"eval_{condition.replace(' ', '_')}.jsonl")
    cmd = [hydra_rt, "sim", "eval", "--task", task, "--episodes", episodes, "--seed", EVAL_SEED,
           "--json", summary] + extra + [b for _, b in blobs]
    log("  " + run(cmd, capture=True).strip().replace("\n", "\n  "))
    rows = [json.loads(line) for line in open(summary)]
    for ((policy, precision, seed), _), row in zip(blobs, rows):
        row.update(policy=policy, precision=precision, condition=condition, training_seed=seed)
    return rows


def picture(hydra_rt, task, blob, row, work, docs):
    """One HYDRA fp32 episode drawn: the first nominal success (else the first episode)."""
    seed = (row["success_seeds"] or [row["first_seed"]])[0]
    events = os.path.join(work, "episode_events.jsonl")
    run([hydra_rt, "sim", "eval", "--task", task, "--episodes", 1, "--seed", seed,
         "--events", events, blob])
    os.makedirs(docs, exist_ok=True)
    png = os.path.join(docs, f"closed_loop_{task}.png")
    log(f"  seed {seed} ({'a success' if row['success_seeds'] else 'no success to show'}): "
        + run([hydra_rt, "plot", events, "--out", png], capture=True).strip())


def wilson(successes, n, z=1.959963984540054):
    """The 95% Wilson score interval (as sim/eval_summary.cc, for the pooled rows)."""
    p, z2n = successes / n, z * z / n
    centre = (p + z2n / 2) / (1 + z2n)
    half = z * math.sqrt(p * (1 - p) / n + z2n / (4 * n)) / (1 + z2n)
    return max(0.0, centre - half), min(1.0, centre + half)


def pooled(rows):
    """One row per task x policy x precision x condition over its training seeds: successes
    and episodes summed, the per-episode statistics averaged weighted by episodes."""
    groups = {}
    for r in rows:
        groups.setdefault((r["task"], r["policy"], r["precision"], r["condition"]), []).append(r)
    out = []
    for (task, policy, precision, condition), rs in groups.items():
        n = sum(r["episodes"] for r in rs)
        k = sum(r["successes"] for r in rs)
        mean = lambda key: sum(r[key] * r["episodes"] for r in rs) / n
        out.append(dict(task=task, policy=policy, precision=precision, condition=condition,
                        training_seed="pooled", episodes=n, successes=k, success_rate=k / n,
                        success_95=list(wilson(k, n)),
                        unstable_episodes=sum(r["unstable_episodes"] for r in rs),
                        **{key: mean(key) for key in ("mean_ticks", "latches", "reached",
                                                      "timeouts", "unsafe_rejections",
                                                      "unsafe_releases", "control_ms_mean")}))
    return out


def percent(x):
    return f"{100 * x:.0f}%"


def table(rows):
    head = ("| task | policy | weights | condition | training seed | success [95% CI] | unstable "
            "| ticks | latched | reached | timed out | unsafe (rej/rel) | loop ms/tick |\n|"
            + "---|" * 13)
    lines = [head]
    for r in rows:
        lo, hi = r["success_95"]
        lines.append(
            f"| {r['task']} | {r['policy']} | {r['precision']} | {r['condition']} | "
            f"{r['training_seed']} | {percent(r['success_rate'])} [{percent(lo)}, {percent(hi)}] | "
            f"{r['unstable_episodes']} | {r['mean_ticks']:.0f} | {r['latches']:.1f} | "
            f"{r['reached']:.1f} | {r['timeouts']:.1f} | "
            f"{r['unsafe_rejections']:.1f}/{r['unsafe_releases']:.1f} | {r['control_ms_mean']:.3f} |")
    return "\n".join(lines)


def versions(rows, tuning, times):
    import numpy
    import torch
    git = lambda *args: subprocess.run(["git", *args], cwd=REPO, text=True,
                                       capture_output=True).stdout.strip()
    return dict(torch=torch.__version__, numpy=numpy.__version__,
                mujoco=sorted({r["mujoco_version"] for r in rows}),
                python=platform.python_version(), commit=git("rev-parse", "HEAD"),
                uncommitted_changes=bool(git("status", "--porcelain")), tuning=tuning, times=times)


def keep_logs(work_root, results):
    """Every training run's train.log and losses.csv under results/logs/<task>/<policy>/<run>/."""
    logs = os.path.join(results, "logs")
    runs = [d for d, _, files in os.walk(work_root)
            if "train.log" in files and not os.path.abspath(d).startswith(os.path.abspath(logs))]
    for d in runs:
        dst = os.path.join(logs, os.path.relpath(d, work_root))
        os.makedirs(dst, exist_ok=True)
        for f in ("train.log", "losses.csv"):
            shutil.copy(os.path.join(d, f), dst)


def pipeline(a):
    size = dict(SIZES["small" if a.small else "full"])
    for key in ("demos", "steps", "episodes"):
        if getattr(a, key) is not None:
            size[key] = getattr(a, key)
    for key, cast in (("seeds", int), ("tune_lr", float), ("tune_hidden", int)):
        if getattr(a, key):
            size[key] = tuple(cast(x) for x in getattr(a, key).split(","))
    size["checkpoint_every"] = min(size["checkpoint_every"], size["steps"])
    if len(size["seeds"]) < 1 or len(set(size["seeds"])) != len(size["seeds"]):
        raise ValueError(f"--seeds must list distinct training seeds, got {size['seeds']}")
    hydra_rt, results = a.hydra_rt, a.results or a.work
    os.makedirs(a.work, exist_ok=True)
    os.makedirs(results, exist_ok=True)
    t_start = time.monotonic()
    rows, times, tuning = [], {}, {}
    for task in a.tasks.split(","):
        work = os.path.join(a.work, task)
        os.makedirs(work, exist_ok=True)
        log(f"== {task}: {size['demos']} demos, up to {size['steps']} train steps, "
            f"training seeds {', '.join(map(str, size['seeds']))}")
        t0 = time.monotonic()
        npz, hdf5 = make_demos(hydra_rt, task, size["demos"], work)
        t1 = time.monotonic()
        trained = tune_and_train(hdf5, object_dim(npz), size, work)
        t2 = time.monotonic()
        blobs = []
        for policy, entry in trained.items():
            for seed, run_dir in entry["runs"].items():
                exported = export_all(hydra_rt, run_dir, entry["choice"]["steps"],
                                      f"{policy} seed {seed}")
                blobs += [((policy, precision, seed), b) for precision, b in exported.items()]
        task_rows = []
        for condition, policies in CONDITIONS:
            chosen = [b for b in blobs if b[0][0] in policies]
            task_rows += evaluate(hydra_rt, task, chosen, size["episodes"], work, condition,
                                  condition_args(condition, a))
        for r in task_rows:
            r.update(trained[r["policy"]]["choice"])
        rows += task_rows
        t3 = time.monotonic()
        times[task] = dict(demos_s=t1 - t0, train_s=t2 - t1, eval_s=t3 - t2)
        tuning[task] = {p: dict(e["choice"], runs={s: os.path.relpath(d, a.work)
                                                   for s, d in e["runs"].items()})
                        for p, e in trained.items()}
        log(f"  {task}: demos {t1 - t0:.0f} s, tuning and training {t2 - t1:.0f} s, "
            f"export + evaluation {t3 - t2:.0f} s")
        if a.docs:
            first = next(r for r in task_rows if r["policy"] == "hydra"
                         and r["precision"] == "fp32" and r["condition"] == "nominal")
            picture(hydra_rt, task, dict(blobs)[("hydra", "fp32", first["training_seed"])],
                    first, work, a.docs)
    text = table(rows) + "\n\nPooled over the training seeds:\n\n" + table(pooled(rows))
    with open(os.path.join(results, "results.md"), "w") as f:
        f.write(text + "\n")
    with open(os.path.join(results, "results.jsonl"), "w") as f:
        for r in rows:
            f.write(json.dumps(dict(r, blob=os.path.relpath(r["blob"], a.work))) + "\n")
    keep_logs(a.work, results)
    with open(os.path.join(results, "versions.json"), "w") as f:
        json.dump(versions(rows, tuning, times), f, indent=1)
    log("\n" + text)
    log(f"\npipeline: {time.monotonic() - t_start:.0f} s in all; wrote "
        f"{os.path.join(results, 'results.md')}, results.jsonl, versions.json and logs/")
    return 0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--small", action="store_true", help="CI size: few demos, steps, episodes")
    p.add_argument("--work", default=os.path.join(REPO, "out", "closed_loop"))
    p.add_argument("--results", help="where results.jsonl, results.md, versions.json and logs/ "
                   "go (default: --work; the committed ones: docs/closed_loop)")
    p.add_argument("--tasks", default="transport,insert")
    p.add_argument("--demos", type=int)
    p.add_argument("--steps", type=int, help="training steps of a tuning run (the most a run gets)")
    p.add_argument("--episodes", type=int)
    p.add_argument("--seeds", help="training seeds, e.g. 0,1,2 (the first one tunes)")
    p.add_argument("--tune-lr", help="learning rates every policy is tuned over, e.g. 1e-3,3e-4")
    p.add_argument("--tune-hidden", help="the LSTM / head widths every policy is tuned over")
    p.add_argument("--action-noise", type=float, default=0.004, help="perturbed: dpos noise std (m)")
    p.add_argument("--push-tick", type=int, default=5, help="perturbed: tick of the object push")
    p.add_argument("--push-velocity", default="0,0.4,0", help="perturbed: push velocity (m/s)")
    p.add_argument("--docs", help="write one episode picture per task here (e.g. docs)")
    p.add_argument("--hydra-rt", default=hydra_rt_path())
    a = p.parse_args(argv)
    try:
        return pipeline(a)
    except (OSError, RuntimeError, ValueError) as e:
        print(f"pipeline: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
