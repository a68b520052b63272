"""The accuracy gate: the precision per tensor group that keeps a policy's
decisions on the user's own episode, measured with the real C++ runtime.

  python3 -m exporter.export ... --dtype auto --observations EP.npz [--bound action=1e-2]
                                  [--threads N]
  python3 -m exporter.gate BLOB --observations EP.npz [--float F32_BLOB|CHECKPOINT] [--write]
                           [--threads N]

The episode's last HELD_OUT_FRACTION of ticks is held out (or, with
export's --held-out EP2.npz,..., those whole episodes): the search below sees
only the other ticks (the calibration ticks); a mix it would pick
is kept only if it also keeps every decision, with both safety rules
(exporter/accuracy.py), and the bounds on the held-out ticks, and the
accuracy table records both.

Search (greedy per group; exporter/accuracy.py defines "kept"):
 1. all f32; if it already fails, the blob is fp32 and the reasons are given;
 2. each group alone at each of its reduced options (KIND_OPTIONS order, most
    accurate first, without those the runtime's CPU level has no fast kernel
    for or the group does not take: quantize.group_options; a failed option
    stops that group's list), the
    rest f32;
 3. every group at its fastest option that passed alone; while that mix fails,
    one group goes back one option: of the groups whose option alone cost at
    least the mix's excess (severity - 1: no smaller one can mend the mix by
    itself; all groups if none did), the one that cost the most accuracy
    alone per unit of its work;
 4. once a mix passes, each group in GROUPS order (not timed, so the order is
    the same every run) tries its next faster option that passed alone
    again, kept while the mix passes (regain_steps): a group stepped back
    for an earlier mix may fit once a later group stepped back too. A mix
    measured before is not run again.
Speed (a cost model): KIND_OPTIONS lists each kind's options slowest first,
and a group's work is its share of fp32's tick (group_ms): one `hydra-rt
bench` of the fp32 blob gives each stage's median (encoder, lstm, heads),
split over the stage's groups by their multiply-accumulates per tick
(group_work). MACs alone would not do: a conv reuses each weight over its
pixels, a GEMV reads every weight once a tick, so the LSTM and heads take
far more time per MAC, and stepping their cheap f16 back first loses speed
for almost no accuracy. Timing each group alone on this shared 2-core
machine moved by more than the LSTM's whole cost. The final pick is timed
against fp32 with `hydra-rt bench` on --threads policy threads (the
deployment's: an int8 stage that wins on one thread can lose on two), about
BENCH_MS of ticks each, in turn, the lower of TIMING_ROUNDS, and kept only
if faster by SPEED_TOLERANCE (so timing noise
decides only between a mix and its safer step back, and only when they are
within that tolerance of each other); if it is not, every reduced group
steps back one option (int8 -> f16 -> f32) and that mix is measured and timed,
until one is faster or all is fp32.

`python3 -m exporter.gate` measures an existing blob on a new episode against
its float policy (the blob itself when it is all f32, else --float) and with
--write stores the new table in it. Exit 0: the blob passes, 1: it fails, 2:
bad input."""
import argparse
import os
import sys
import tempfile

import numpy as np
import torch

from exporter.accuracy import DECOUPLED_SAFETY, DEFAULT_BOUNDS, SAFETY, failures, measure
from exporter.blob_format import BF16, read_blob_tensors, write_blob
from exporter.provenance import with_accuracy
from exporter.blob_to_torch import load_blob_policy
from exporter.fold import policy_tensors
from exporter.observations import load_observations
from exporter.quantize import (GROUPS, INT_MAX, blob_tensors, group_options, model_groups,
                               tensor_group)
from exporter.reference import OUTPUTS, record
from exporter.runtime_cli import (HydraRtError, bench_stages, bench_tick_ms, check_threads,
                                  hydra_rt_path, run_episode)
from models.checkpoint import TRUST_FLAG, CheckpointError, read_policy_checkpoint
from models.errors import error_message

FORMAT = "hydra-accuracy"
BENCH_MS = 3000  # per timing; at least MIN_BENCH_TICKS ticks
MIN_BENCH_TICKS = 10
TIMING_ROUNDS = 3
SPEED_TOLERANCE = 0.05  # a mix must beat fp32's tick by 5% to be kept
HELD_OUT_FRACTION = 1 / 3
BLOB_DTYPE_PRECISION = {np.dtype(np.float32): "f32", np.dtype(np.float16): "f16",
                        np.dtype(np.int8): "int8", BF16: "bf16", np.dtype(np.int16): "int16"}


def parse_bounds(text):
    """"action=1e-2,waypoint=2e-2" -> {output: bound}, over DEFAULT_BOUNDS."""
    bounds = dict(DEFAULT_BOUNDS)
    for item in filter(None, (s.strip() for s in (text or "").split(","))):
        key, _, value = item.partition("=")
        key = key.strip()
        if key not in OUTPUTS:
            raise ValueError(f"--bound: unknown output '{key}' (outputs: {', '.join(OUTPUTS)})")
        try:
            bounds[key] = float(value)
        except ValueError:
            bounds[key] = float("nan")
        if not bounds[key] > 0:
            raise ValueError(f"--bound {key}: needs a positive number, got '{value.strip()}'")
    return bounds


def describe(precision):
    """{group: option} -> "stem=int8,layer1=f32,..." (the --precision spec)."""
    return ",".join(f"{g}={o}" for g, o in precision.items())


def summary(table):
    errors = ", ".join(f"{k} {v:.2e}" for k, v in table["max_abs_error"].items())
    decisions = ", ".join(f"{k} {d['kept']}/{d['ticks']} kept, "
                          f"headroom {d['smallest_headroom']:.3g}"
                          for k, d in table["decisions"].items())
    return f"{errors}; {decisions}" if decisions else errors


def severity(table):
    """How far a table is from failing, as one number (>= 1 fails)."""
    worst = max([table["max_abs_error"][k] / b for k, b in table["bounds"].items()] + [0.0])
    for d in table["decisions"].values():
        worst = max(worst, np.inf if d["flipped_ticks"] else SAFETY / d["smallest_headroom"],
                    DECOUPLED_SAFETY / d["decoupled_headroom"])
    return worst


def mix_severity(table):
    """A measured mix's severity: the worse of its calibration and held-out ticks."""
    return max(severity(table), severity(table["held_out"]) if "held_out" in table else 0.0)


def step_back_group(choice, alone, work, mix):
    """The group of the failing mix `choice` (severity `mix`) to step back:
    among the reduced groups whose option alone (`alone`: severity per
    (group, option)) cost at least the mix's excess, or all if none did, the
    one with the most of that cost per unit of `work`."""
    reduced = [g for g, option in choice.items() if option != "f32"]
    able = [g for g in reduced if alone[g, choice[g]] >= mix - 1] or reduced
    return max(able, key=lambda g: alone[g, choice[g]] / work[g] if work[g] > 0 else np.inf)


def regain_steps(choice, passed, passes):
    """Step 4: `choice` after each group in GROUPS order moved to its next
    faster option in `passed` ({group: the options that passed alone,
    slowest first}) for as long as passes(mix)."""
    for g in [g for g in GROUPS if g in choice]:
        options = passed[g]
        while options.index(choice[g]) + 1 < len(options):
            trial = {**choice, g: options[options.index(choice[g]) + 1]}
            if not passes(trial):
                break
            choice = trial
    return choice


def split_ticks(ticks):
    """(calibration ticks, held-out ticks): the last HELD_OUT_FRACTION held out
    (none for episodes under 3 ticks)."""
    held = int(round(ticks * HELD_OUT_FRACTION)) if ticks >= 3 else 0
    return slice(0, ticks - held), slice(ticks - held, ticks)


def ticks_of(outputs, ticks):
    return {k: v[ticks] for k, v in outputs.items()}


def joined(parts):
    """One {output: [T, ...]} of several, ticks one after another."""
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


class Part:
    """Ticks of one episode the gate measures on, with the float policy's outputs."""

    def __init__(self, episode, reference, ticks=slice(None)):
        self.episode, self.reference, self.ticks = episode, ticks_of(reference, ticks), ticks

    def outputs(self, got):
        return ticks_of(got[self.episode], self.ticks)


class Gate:
    """Measures candidate precisions of one float policy on its calibration
    ticks, and the mix it would pick also on the held-out ones: `held_out`, a
    list of (episode, reference outputs) held out whole, or by default the
    last HELD_OUT_FRACTION of `episode`."""

    def __init__(self, config, tensors, reference, episode, bounds, binary=None, log=print,
                 threads=1, held_out=()):
        self.config, self.tensors, self.reference = config, tensors, reference
        if held_out:
            self.calibration = Part(episode, reference)
            self.held_out = [Part(e, r) for e, r in held_out]
        else:
            calibration, held = split_ticks(len(reference["action"]))
            self.calibration = Part(episode, reference, calibration)
            self.held_out = [Part(episode, reference, held)] if held.stop > held.start else []
        self.episode, self.bounds, self.binary, self.log = episode, bounds, binary, log
        self.threads = threads  # policy threads of every timing (outputs do not depend on it)
        self.groups = model_groups(tensors)
        self.f32 = {g: "f32" for g in self.groups}
        self.candidates = 0
        self.bench_ticks = MIN_BENCH_TICKS
        self.base = None  # fp32's table, once measured
        self._tmp = tempfile.TemporaryDirectory()
        self._written = {}  # file name -> the precision it holds
        self._measured = {}  # (precision items, final) -> evaluate's result

    def blob(self, precision):
        """A blob of `precision`: fp32's is kept, any other overwrites the last."""
        name = "f32.hblob" if precision == self.f32 else "candidate.hblob"
        path = os.path.join(self._tmp.name, name)
        if self._written.get(name) != precision:
            write_blob(path, self.config, blob_tensors(self.tensors, precision))
            self._written[name] = dict(precision)
        return path

    def evaluate(self, precision, final=True):
        """(table of the calibration ticks with the held-out ticks' table under
        "held_out", reasons it fails); a `final` mix must pass on the held-out
        ticks and on the whole episode too."""
        key = (tuple(sorted(precision.items())), final)
        if key not in self._measured:
            self._measured[key] = self._evaluate(precision, final)
        return self._measured[key]

    def _evaluate(self, precision, final):
        self.candidates += 1
        blob = self.blob(precision)
        parts = [self.calibration] + self.held_out
        got = {e: run_episode(blob, e, self.binary) for e in {p.episode for p in parts}}
        table = measure(self.calibration.reference, self.calibration.outputs(got), self.bounds)
        why = failures(table)
        if self.held_out:
            table["held_out"] = measure(joined([p.reference for p in self.held_out]),
                                        joined([p.outputs(got) for p in self.held_out]),
                                        self.bounds)
            table["held_out"]["episodes"] = sorted({os.path.basename(p.episode)
                                                    for p in self.held_out})
            if final:
                whole = failures(measure(joined([p.reference for p in parts]),
                                         joined([p.outputs(got) for p in parts]), self.bounds))
                why = why + [f"held-out ticks: {w}" for w in failures(table["held_out"])] + \
                    [f"all ticks: {w}" for w in whole if w not in why]
        changed = {g: o for g, o in precision.items() if o != "f32"} or {"all": "f32"}
        self.log(f"  candidate {self.candidates}: {describe(changed)}: {summary(table)}"
                 f" -> {'ok' if not why else 'FAIL: ' + '; '.join(why)}")
        return table, why

    def search(self):
        """(precision, its table, reasons it is fp32 or empty)."""
        self.base, why = self.evaluate(self.f32)
        if why:
            return self.f32, self.base, ["even fp32 fails the gate: " + "; ".join(why)]
        work = group_ms(group_work(self.config, self.tensors), self.calibrate_bench())
        allowed = {g: ["f32"] for g in self.groups}
        alone = {}  # (group, option) -> its severity alone
        for g in self.groups:
            for option in group_options(g, self.cpu, self.config)[1:]:
                table, why = self.evaluate({**self.f32, g: option}, final=False)
                if why:
                    break
                alone[g, option] = severity(table)
                allowed[g].append(option)
        passed = {g: list(options) for g, options in allowed.items()}
        choice = {g: allowed[g][-1] for g in self.groups}
        while choice != self.f32:
            table, why = self.evaluate(choice)
            if not why:
                choice = regain_steps(choice, passed, lambda mix: not self.evaluate(mix)[1])
                return choice, self.evaluate(choice)[0], []
            worst = step_back_group(choice, alone, work, mix_severity(table))
            allowed[worst].pop()
            choice[worst] = allowed[worst][-1]
        return self.f32, self.base, ["no group passes the gate in reduced precision"]

    def step_back(self, precision):
        """Every reduced group one option back towards f32 (int8 -> f16 -> f32)."""
        back = {}
        for g, option in precision.items():
            options = group_options(g, self.cpu, self.config)
            back[g] = options[max(0, options.index(option) - 1)]
        return back

    def calibrate_bench(self):
        """Sets the ticks per timing from fp32's tick (about BENCH_MS) and the
        runtime's CPU level (self.cpu); fp32's median stage times ({stage: ms},
        "tick" the whole tick)."""
        self.cpu, stages = bench_stages(self.blob(self.f32), self.bench_ticks, self.threads,
                                        self.binary)
        self.bench_ticks = max(MIN_BENCH_TICKS, int(BENCH_MS / stages["tick"]))
        return stages

    def bench(self, precision, path=None):
        """Median tick (ms) of the blob of `precision` (or the blob at `path`)."""
        return bench_tick_ms(path or self.blob(precision), self.bench_ticks, self.threads,
                             binary=self.binary)

    def tick_ms(self, precision, path=None):
        """Median tick (ms) of `precision` (or `path`) and of fp32: the lower of
        TIMING_ROUNDS timings each, taken in turn (other jobs on a shared machine
        slow one timing, rarely both rounds)."""
        rounds = [(self.bench(precision, path), self.bench(self.f32)) for _ in range(TIMING_ROUNDS)]
        return {"blob": min(r[0] for r in rounds), "f32": min(r[1] for r in rounds),
                "threads": self.threads}


def group_work(config, tensors):
    """{group: multiply-accumulates per tick}: a conv's weights times its output
    positions (stem at 1/2 of the crop, layerN at 1/2^(N+1)) times the cameras."""
    cams = config["cameras"]
    work = {}
    for name, arr in tensors.items():
        group = tensor_group(name)
        if group is None:
            continue
        macs = arr.size
        if GROUPS[group] == "conv":
            scale = 2 if group == "stem" else 2 ** (int(group[-1]) + 1)
            macs *= -(-cams[0]["crop_height"] // scale) * -(-cams[0]["crop_width"] // scale)
            macs *= len(cams) if config["shared_trunk"] else 1
        work[group] = work.get(group, 0) + macs
    return work


# The stage each non-encoder group runs in (runtime/net/program_builder.cc);
# the conv groups and "feature" run in the encoder stages.
GROUP_STAGE = {"lstm": "lstm", "post_lstm": "heads", "action": "heads", "mode": "heads",
               "sparse": "heads"}


def group_ms(work, stage_ms):
    """{group: ms of fp32's tick}: each stage's median split over its groups
    by their multiply-accumulates (`work`, group_work's); `stage_ms` is
    bench_stages' (encoder stages "encoder:<cameras>")."""
    stage_of = {g: GROUP_STAGE.get(g, "encoder") for g in work}
    ms = {"encoder": sum(v for k, v in stage_ms.items() if k.startswith("encoder:")),
          "lstm": stage_ms.get("lstm", 0.0), "heads": stage_ms.get("heads", 0.0)}
    macs = {}
    for g, stage in stage_of.items():
        macs[stage] = macs.get(stage, 0) + work[g]
    return {g: ms[stage_of[g]] * work[g] / macs[stage_of[g]] for g in work}


def document(table, precision, episode, tick_ms, candidates):
    """The accuracy table as stored in the blob's metadata (app/accuracy_table.h)."""
    doc = {"format": FORMAT, "episode": os.path.basename(episode), "ticks": table["ticks"],
           "safety": SAFETY, "decoupled_safety": DECOUPLED_SAFETY, "precision": precision,
           "max_abs_error": table["max_abs_error"], "bounds": table["bounds"],
           "decisions": _decisions(table), "tick_ms": tick_ms, "candidates": candidates}
    if "held_out" in table:
        held = table["held_out"]
        doc["held_out"] = {"ticks": held["ticks"], "episodes": held["episodes"],
                           "max_abs_error": held["max_abs_error"], "decisions": _decisions(held)}
    return doc


def _decisions(table):
    return {k: {f: d[f] for f in ("ticks", "kept", "smallest_reference_margin",
                                  "smallest_margin_tick", "smallest_headroom",
                                  "largest_lead_error", "decoupled_headroom")}
            for k, d in table["decisions"].items()}


def choose(policy, episode, bounds, binary=None, log=print, threads=1, held_out=()):
    """Runs the gate on a float policy: (precision, accuracy document, reasons it is fp32).
    `threads`: the policy threads the candidates are timed on (the deployment's);
    `held_out`: episodes the search does not see (default: `episode`'s last third)."""
    obs = load_observations(episode, policy.cfg)
    held = [(e, record(policy, load_observations(e, policy.cfg))) for e in held_out]
    gate = Gate(policy.cfg.to_dict(), policy_tensors(policy), record(policy, obs), episode,
                bounds, binary, log, threads, held)
    held_ticks = sum(len(p.reference["action"]) for p in gate.held_out)
    log(f"gate: {len(gate.groups)} groups on {episode} "
        f"({len(gate.calibration.reference['action'])} ticks searched, {held_ticks} held out"
        f"{' in ' + ', '.join(held_out) if held_out else ''}), bounds {bounds}, decisions kept "
        f"with headroom >= {SAFETY:g} and decoupled headroom >= {DECOUPLED_SAFETY:g}")
    precision, table, reasons = gate.search()
    tick_ms = gate.tick_ms(precision)
    # Not faster (an option's kernel can lose to f32 on this CPU): every group
    # steps back one option and the mix is measured and timed again.
    slower = []
    while not reasons and not faster(tick_ms) and precision != gate.f32:
        slower.append(f"{describe(precision)} ({tick_ms['blob']:.1f} vs {tick_ms['f32']:.1f} ms)")
        log(f"  not faster than fp32: {slower[-1]}")
        precision = gate.step_back(precision)
        if precision == gate.f32:
            break
        table, why = gate.evaluate(precision)
        if why:
            continue
        tick_ms = gate.tick_ms(precision)
    if not reasons and (precision == gate.f32 or not faster(tick_ms)):
        reasons = ["no passing mix is faster than fp32: " + "; ".join(slower)]
        precision, table = gate.f32, gate.base
        tick_ms["blob"] = tick_ms["f32"]
    return precision, document(table, precision, episode, tick_ms, gate.candidates), reasons


def faster(tick_ms):
    return tick_ms["blob"] < tick_ms["f32"] * (1 - SPEED_TOLERANCE)


def print_document(doc, reasons=()):
    """The gate's verdict and accuracy table, as export and the gate print them."""
    if reasons:
        print("gate: fp32: " + "; ".join(reasons))
    print(f"gate: precision {describe(doc['precision'])}")
    errors = ", ".join(f"{k} {v:.2e}" for k, v in doc["max_abs_error"].items())
    print(f"gate: max abs error {errors}")
    for label, part in [("", doc)] + ([("held-out ", doc["held_out"])] if "held_out" in doc else []):
        for name, d in part["decisions"].items():
            print(f"gate: {label}{name} kept on {d['kept']}/{d['ticks']} ticks, smallest "
                  f"reference margin {d['smallest_reference_margin']:.3g} (tick "
                  f"{d['smallest_margin_tick']}), headroom {d['smallest_headroom']:.3g} (needs "
                  f"{doc['safety']:g}), decoupled {d['decoupled_headroom']:.3g} (needs "
                  f"{doc['decoupled_safety']:g})")
    if "held_out" in doc:
        errors = ", ".join(f"{k} {v:.2e}" for k, v in doc["held_out"]["max_abs_error"].items())
        print(f"gate: held-out ticks ({doc['held_out']['ticks']} of "
              f"{', '.join(doc['held_out']['episodes'])}): max abs error {errors}")
    t = doc["tick_ms"]
    print(f"gate: tick {t['blob']:.1f} ms vs fp32 {t['f32']:.1f} ms (x{t['f32'] / t['blob']:.2f}, "
          f"hydra-rt bench on {t['threads']} thread(s), the lower of {TIMING_ROUNDS} in turn; "
          f"{doc['candidates']} candidate(s) evaluated)")


def _tensor_precision(t):
    """A tensor's precision: its storage dtype's, int8 within +-63 being int7."""
    p = BLOB_DTYPE_PRECISION[t.array.dtype]
    seven_bit = p == "int8" and np.abs(t.array.astype(np.int16)).max(initial=0) <= INT_MAX["int7"]
    return "int7" if seven_bit else p


def blob_precision(tensors):
    """{group: precision} of a blob's [Tensor], in GROUPS order."""
    found = {tensor_group(t.name): _tensor_precision(t) for t in tensors}
    return {g: found[g] for g in GROUPS if g in found}


def _float_policy(path, trust):
    if path.endswith(".hblob"):
        _, tensors, _ = read_blob_tensors(path)
        if any(t.array.dtype != np.float32 for t in tensors):
            raise ValueError(f"{path} holds reduced-precision weights; pass --float with the "
                             "f32 blob or checkpoint it was exported from")
        return load_blob_policy(path)
    return read_policy_checkpoint(path, trust)[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("blob")
    ap.add_argument("--observations", required=True, help="the episode npz (obs/<key> arrays)")
    ap.add_argument("--float", dest="float_source",
                    help="the float policy: an f32 .hblob or a hydra-rt checkpoint "
                    "(default: BLOB itself when it is all f32)")
    ap.add_argument("--bound", help="max abs error per output, default " +
                    ",".join(f"{k}={v:g}" for k, v in DEFAULT_BOUNDS.items()))
    ap.add_argument("--write", action="store_true", help="store the measured table in BLOB")
    ap.add_argument("--hydra-rt", default=hydra_rt_path())
    ap.add_argument("--threads", type=int, default=1,
                    help="policy threads to time the blob and fp32 on (default 1)")
    ap.add_argument(TRUST_FLAG, dest="trust_checkpoint", action="store_true",
                    help="--float checkpoint: unpickle even non-weight types (runs its code)")
    args = ap.parse_args(argv)
    torch.set_num_threads(max(1, torch.get_num_threads()))
    try:
        config, tensors, stored = read_blob_tensors(args.blob)
        policy = _float_policy(args.float_source or args.blob, args.trust_checkpoint)
        if policy.cfg.to_dict() != config:
            raise ValueError(f"the float policy's config differs from {args.blob}'s")
        bounds = parse_bounds(args.bound)
        obs = load_observations(args.observations, policy.cfg)
        check_threads(args.threads)
        gate = Gate(config, policy_tensors(policy), record(policy, obs), args.observations,
                    bounds, args.hydra_rt, threads=args.threads)
        table = measure(gate.reference, run_episode(args.blob, args.observations, args.hydra_rt),
                        bounds)
        gate.calibrate_bench()
        doc = document(table, blob_precision(tensors), args.observations,
                       gate.tick_ms(None, args.blob), candidates=1)
    except (OSError, ValueError, HydraRtError, CheckpointError) as e:
        print(f"gate: {error_message(e)}", file=sys.stderr)
        return 2
    why = failures(table)
    print_document(doc)
    print("gate: " + ("FAIL: " + "; ".join(why) if why else "PASS"))
    if args.write:
        write_blob(args.blob, config, tensors, with_accuracy(stored, doc))
        print(f"gate: stored the table in {args.blob}")
    return 1 if why else 0


if __name__ == "__main__":
    sys.exit(main())
