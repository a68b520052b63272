"""HYDRA vs BC-RNN in closed loop, end to end: demos -> train -> export -> evaluate.

    /usr/bin/python3 -m sim.pipeline [--small] [--work DIR] [--tasks transport,insert]
        [--demos N] [--steps N] [--hidden H] [--episodes N] [--docs DIR]

Per task:
  1. `hydra-rt sim demos`: the scripted expert's click-labelled demos (seeds 0..),
     then models.datasets.convert -> robomimic HDF5 with mask/train, mask/valid;
  2. models.train twice on the same demos and seed, HYDRA and --bc-rnn, side by
     side (one torch thread each), each ending with its fp32 blob + parity reference;
  3. the same checkpoints exported as f16 (LSTM and heads in f16) and int8
     (every LSTM and head matrix int8, per-channel), and `hydra-rt check` on fp32;
  4. `hydra-rt sim eval` of every blob on the same held-out seeds, nominal and
     perturbed (action noise; the object pushed early in the episode).
Prints one table (success with 95% interval, episode length, waypoint events,
per-tick loop time) and writes it to WORK/results.md and WORK/results.jsonl;
with --docs, also one episode picture per task (`hydra-rt plot`).
--small is the CI size: it checks that the loop runs and reports, not a success rate.
"""
import argparse
import json
import os
import subprocess
import sys
import time

from exporter.runtime_cli import hydra_rt_path
from models.config import LowDimSpec, ModelConfig

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EVAL_SEED = 1000000  # held out: demos use seeds 0..demos-1
SIZES = {  # demos, train steps, LSTM/head width, batch, Adam step size, eval episodes
    "small": dict(demos=6, steps=30, hidden=16, batch=4, lr=1e-3, episodes=2),
    "full": dict(demos=200, steps=20000, hidden=128, batch=16, lr=1e-3, episodes=50),
}
PRECISIONS = (("fp32", None), ("f16", ["--dtype", "f16"]),
              ("int8", ["--dtype", "int8", "--precision", "linear=int8"]))


def log(msg):
    print(msg, flush=True)


def run(cmd, capture=False):
    """Runs cmd; a failure raises with its output, so the pipeline stops naming the step."""
    r = subprocess.run([str(c) for c in cmd], cwd=REPO, text=True,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {r.returncode}:\n{r.stdout}")
    return r.stdout if capture else None


def model_config(object_dim, hidden):
    low = [LowDimSpec("ee_position", 3), LowDimSpec("ee_orientation", 4),
           LowDimSpec("gripper_pos", 1), LowDimSpec("object", object_dim)]
    return ModelConfig(
        cameras=[], low_dim=low, feature_order=[d.name for d in low], lstm_layers=2,
        lstm_hidden=hidden, post_lstm_dim=hidden, action_dim=7, action_hidden=[hidden, hidden],
        mode_hidden=[hidden, hidden], sparse_hidden=[hidden, hidden, hidden]).validate()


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


def train_both(hdf5, config, size, work, seed):
    """HYDRA and BC-RNN trained side by side, one torch thread each; returns {name: run dir}."""
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    runs, procs = {}, []
    for name, extra in (("hydra", []), ("bc_rnn", ["--bc-rnn"])):
        out = os.path.join(work, name)
        runs[name] = out
        cmd = [sys.executable, "-m", "models.train", "--data", hdf5, "--filter-key", "train",
               "--valid-key", "valid", "--config", config, "--out", out, "--steps", size["steps"],
               "--batch-size", size["batch"], "--lr", size["lr"], "--seed", seed,
               "--controller", "real",
               "--log-every", max(1, size["steps"] // 10)] + extra
        logf = open(os.path.join(work, f"train_{name}.log"), "w")
        procs.append((name, subprocess.Popen([str(c) for c in cmd], cwd=REPO, env=env, text=True,
                                             stdout=logf, stderr=subprocess.STDOUT), logf))
    for name, p, logf in procs:
        p.wait()
        logf.close()
        text = open(logf.name).read()
        if p.returncode != 0:
            raise RuntimeError(f"training {name} exited {p.returncode}:\n{text[-3000:]}")
        log(f"  {name}: " + text.strip().splitlines()[-1])
    return runs


def export_all(hydra_rt, run_dir, steps):
    """{precision: blob}: fp32 from training (parity-checked), f16 and int8 re-exported."""
    blobs = {"fp32": os.path.join(run_dir, "policy.hblob")}
    check = run([hydra_rt, "check", blobs["fp32"], os.path.join(run_dir, "policy.href")],
                capture=True)
    log(f"  check {os.path.basename(run_dir)} fp32: " + check.strip().splitlines()[-1])
    checkpoint = os.path.join(run_dir, f"checkpoint_{steps}.pt")
    for name, args in PRECISIONS:
        if args is None:
            continue
        blobs[name] = os.path.join(run_dir, f"policy_{name}.hblob")
        run([sys.executable, "-m", "exporter.export", "--checkpoint", checkpoint,
             "--out", blobs[name]] + args)
    return blobs


def evaluate(hydra_rt, task, blobs, episodes, work, condition, extra):
    """`hydra-rt sim eval` of every blob on the same seeds; returns its JSON summaries."""
    summary = os.path.join(work, f"eval_{condition}.jsonl")
    cmd = [hydra_rt, "sim", "eval", "--task", task, "--episodes", episodes, "--seed", EVAL_SEED,
           "--json", summary] + extra + [b for _, b in blobs]
    log("  " + run(cmd, capture=True).strip().replace("\n", "\n  "))
    rows = [json.loads(line) for line in open(summary)]
    for (label, _), row in zip(blobs, rows):
        row.update(policy=label[0], precision=label[1], condition=condition)
    return rows


def picture(hydra_rt, task, blob, rows, work, docs):
    """One HYDRA fp32 episode drawn: the first nominal success (else the first episode)."""
    row = next(r for r in rows if r["task"] == task and r["policy"] == "hydra"
               and r["precision"] == "fp32" and r["condition"] == "nominal")
    seed = (row["success_seeds"] or [row["first_seed"]])[0]
    events = os.path.join(work, "episode_events.jsonl")
    run([hydra_rt, "sim", "eval", "--task", task, "--episodes", 1, "--seed", seed,
         "--events", events, blob])
    os.makedirs(docs, exist_ok=True)
    png = os.path.join(docs, f"closed_loop_{task}.png")
    log(f"  seed {seed} ({'a success' if row['success_seeds'] else 'no success to show'}): "
        + run([hydra_rt, "plot", events, "--out", png], capture=True).strip())


def percent(x):
    return f"{100 * x:.0f}%"


def table(rows):
    head = ("| task | policy | weights | condition | success [95% CI] | ticks | latched | reached "
            "| timed out | unsafe (rej/rel) | loop ms/tick |\n|" + "---|" * 11)
    lines = [head]
    for r in rows:
        lo, hi = r["success_95"]
        lines.append(
            f"| {r['task']} | {r['policy']} | {r['precision']} | {r['condition']} | "
            f"{percent(r['success_rate'])} [{percent(lo)}, {percent(hi)}] | {r['mean_ticks']:.0f} | "
            f"{r['latches']:.1f} | {r['reached']:.1f} | {r['timeouts']:.1f} | "
            f"{r['unsafe_rejections']:.1f}/{r['unsafe_releases']:.1f} | {r['control_ms_mean']:.3f} |")
    return "\n".join(lines)


def pipeline(a):
    size = dict(SIZES["small" if a.small else "full"])
    for key in ("demos", "steps", "hidden", "episodes"):
        if getattr(a, key) is not None:
            size[key] = getattr(a, key)
    hydra_rt = a.hydra_rt
    os.makedirs(a.work, exist_ok=True)
    t_start = time.monotonic()
    rows, times = [], {}
    for task in a.tasks.split(","):
        work = os.path.join(a.work, task)
        os.makedirs(work, exist_ok=True)
        log(f"== {task}: {size['demos']} demos, {size['steps']} train steps, width {size['hidden']}")
        t0 = time.monotonic()
        npz, hdf5 = make_demos(hydra_rt, task, size["demos"], work)
        config = os.path.join(work, "model.json")
        with open(config, "w") as f:
            f.write(model_config(object_dim(npz), size["hidden"]).to_json())
        t1 = time.monotonic()
        runs = train_both(hdf5, config, size, work, a.seed)
        t2 = time.monotonic()
        blobs = []
        for name, run_dir in runs.items():
            for precision, blob in export_all(hydra_rt, run_dir, size["steps"]).items():
                blobs.append(((name, precision), blob))
        rows += evaluate(hydra_rt, task, blobs, size["episodes"], work, "nominal", [])
        rows += evaluate(hydra_rt, task, blobs, size["episodes"], work, "action noise",
                         ["--action-noise", a.action_noise])
        rows += evaluate(hydra_rt, task, blobs, size["episodes"], work, "push",
                         ["--push-tick", a.push_tick, "--push-velocity", a.push_velocity])
        t3 = time.monotonic()
        times[task] = dict(demos_s=t1 - t0, train_s=t2 - t1, eval_s=t3 - t2)
        log(f"  {task}: demos {t1 - t0:.0f} s, training (both, side by side) {t2 - t1:.0f} s, "
            f"export + evaluation {t3 - t2:.0f} s")
        if a.docs:
            picture(hydra_rt, task, blobs[0][1], rows, work, a.docs)
    text = table(rows)
    with open(os.path.join(a.work, "results.md"), "w") as f:
        f.write(text + "\n")
    with open(os.path.join(a.work, "results.jsonl"), "w") as f:
        for r in rows:
            f.write(json.dumps(dict(r, times=times[r["task"]])) + "\n")
    log("\n" + text)
    log(f"\npipeline: {time.monotonic() - t_start:.0f} s in all; wrote "
        f"{os.path.join(a.work, 'results.md')} and results.jsonl")
    return 0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--small", action="store_true", help="CI size: few demos, steps, episodes")
    p.add_argument("--work", default=os.path.join(REPO, "out", "closed_loop"))
    p.add_argument("--tasks", default="transport,insert")
    p.add_argument("--demos", type=int)
    p.add_argument("--steps", type=int)
    p.add_argument("--hidden", type=int)
    p.add_argument("--episodes", type=int)
    p.add_argument("--seed", type=int, default=0, help="training seed (both policies)")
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
