"""hydra-rt vs PyTorch (and ONNX Runtime) on one exported model, in one run.

usage: /usr/bin/python3 bench/compare.py (MODEL REFERENCE | --preset NAME) [--hydra-rt PATH]
                                         [--ticks N] [--ort] [--also BLOB]... [--json]
MODEL is an f32 blob; its f16 and int8 twins (exporter/quantize.py), and a
bf16-conv twin (conv=bf16) where hydra-rt runs at the avx512bf16 level, are
written to a temporary folder. --preset exports the seeded preset NAME
(authors_84, authors_real: the robot's 216x288 crop, ...) to out/NAME.hblob
and .href first unless they exist. Prints hydra-rt's per-stage table, the
conv kernels' rate against the FMA peak, every runtime's tick, and ratios
(hydra-rt / peer median tick; below 1 means hydra-rt is faster). --ort adds
ONNX Runtime fp32 and int8 on 1 and 2 threads (bench/ort/peer.py; set up by
bench/ort/setup.sh). --also BLOB times another blob of the same policy (the
gate's pick, say) beside them, with its ratios to fp32 and ORT int8. Runs go one after another; progress goes to stderr."""
import argparse
import errno
import json
import os
import re
import subprocess
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)

from bench.conv_flops import conv_flops  # noqa: E402
from exporter.blob_format import read_blob  # noqa: E402
from exporter.quantize import fast_options, quantize_blob  # noqa: E402
from exporter.runtime_cli import cpu_level  # noqa: E402
from models.errors import error_message  # noqa: E402
ORT_RUNS = ("fp32_1t", "fp32_2t", "int8_1t", "int8_2t")  # keys of bench/ort/peer.py's JSON


def ort_summary(ort):
    """ORT's version, peak RSS, int8 fusion counts and int8 accuracy, as text."""
    acc = ort["accuracy"]
    rss = ", ".join(f"{k} {ort[k]['peak_rss_mb']:.0f} MB" for k in ORT_RUNS)
    errors = ", ".join(f"{k} {v:.2g}" for k, v in acc["int8_vs_fp32"].items())
    lines = [f"ONNX Runtime {ort['ort']}; peak RSS: {rss}",
             f"ORT int8 optimized graph: {ort['int8_fused']['fused']}, float Conv/Gemm fed by "
             f"DequantizeLinear: {ort['int8_fused']['dequantize_into_float'] or 'none'}",
             f"ORT int8 vs fp32 on the reference ticks (also its calibration ticks), max abs: "
             f"{errors}"]
    if "int8_mode_agreement" in acc:
        lines[-1] += f"; same mode on {100 * acc['int8_mode_agreement']:.1f}% of ticks"
    return "\n".join(lines)


def progress(text):
    print(f"compare: {text}", file=sys.stderr, flush=True)


def preset_model(name, ticks):
    """out/NAME.hblob and .href of the seeded preset, exported unless present."""
    out = os.path.join(REPO, "out")
    model, reference = (os.path.join(out, f"{name}.{ext}") for ext in ("hblob", "href"))
    if not (os.path.exists(model) and os.path.exists(reference)):
        progress(f"exporting preset {name} to {model}")
        os.makedirs(out, exist_ok=True)
        subprocess.run([sys.executable, "-m", "exporter.export", "--preset", name, "--seed", "0",
                        "--out", model, "--reference", reference, "--ticks", str(ticks)],
                       check=True, cwd=REPO, stdout=subprocess.DEVNULL)
    return model, reference


def conv_kernel_rates(crop, fma_gflops):
    """{"conv"|"winograd": [(conv, GFLOP/s, share of the FMA peak)]} from
    conv_kernels_bench for the crop's encoder shapes (84x84 or 216x288), or {}
    where it has none. Winograd rates count the direct conv's FLOPs."""
    bench = os.path.join(REPO, "build", "bench", "conv_kernels_bench")
    size = {(84, 84): "84", (216, 288): "216x288"}.get(crop)
    if size is None or not os.path.exists(bench):
        return {}
    out = subprocess.run([bench, f"--benchmark_filter=f32/(conv|winograd)/{size}/",
                          "--benchmark_min_time=0.2", "--benchmark_format=json"],
                         check=True, capture_output=True, text=True).stdout
    rates = {}
    for b in json.loads(out)["benchmarks"]:
        _, kind, _, conv = b["name"].split("/")
        gflops = 2 * b["GMAC/s"]
        rates.setdefault(kind, []).append((conv, gflops, gflops / fma_gflops))
    return rates


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("model", nargs="?")
    ap.add_argument("reference", nargs="?")
    ap.add_argument("--preset", help="export this seeded preset to out/ and compare on it")
    ap.add_argument("--hydra-rt", default=os.path.join(REPO, "build", "hydra-rt"))
    ap.add_argument("--ticks", type=int, default=200)
    ap.add_argument("--ort", action="store_true", help="add the ONNX Runtime peer")
    ap.add_argument("--also", action="append", default=[], metavar="BLOB",
                    help="another blob of the same policy (e.g. the gate's pick) timed in the "
                         "same run, with its ratios to hydra-rt fp32 and ORT int8")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if not args.preset and not (args.model and args.reference):
        ap.error("give MODEL and REFERENCE, or --preset NAME")
    try:
        if args.preset:
            args.model, args.reference = preset_model(args.preset, 16)
        for what, path in (("MODEL", args.model), ("REFERENCE", args.reference),
                           ("--hydra-rt", args.hydra_rt)):
            if not os.path.isfile(path):
                raise FileNotFoundError(errno.ENOENT, f"{what} not found", path)
        for path in args.also:
            if not os.path.isfile(path):
                raise FileNotFoundError(errno.ENOENT, "--also blob not found", path)
        with tempfile.TemporaryDirectory(prefix="hydra-compare-") as tmp:
            return compare(args, tmp)
    except subprocess.CalledProcessError as e:
        said = (e.stderr or "").strip().splitlines()
        print(f"compare: {os.path.basename(e.cmd[0])} {' '.join(map(str, e.cmd[1:3]))} ... exited "
              f"{e.returncode}" + (f": {said[-1]}" if said else ""), file=sys.stderr)
    except (OSError, ValueError) as e:
        print(f"compare: {error_message(e)}", file=sys.stderr)
    return 2


def compare(args, tmp):
    twins = {"fp32": args.model}
    for dtype in ("f16", "int8"):
        twins[dtype] = os.path.join(tmp, f"model.{dtype}.hblob")
        quantize_blob(args.model, twins[dtype], dtype)
    int8_model = twins["int8"]
    bf16 = "bf16" in fast_options("conv", cpu_level(args.model, args.hydra_rt))
    if bf16:
        twins["bf16"] = os.path.join(tmp, "model.bf16.hblob")
        quantize_blob(args.model, twins["bf16"], "f32", "conv=bf16")

    def bench(model, threads, json_out=True):
        progress(f"hydra-rt bench {os.path.basename(model)} on {threads} thread(s)")
        cmd = [args.hydra_rt, "bench", model, "--reference", args.reference,
               "--ticks", str(args.ticks), "--threads", str(threads)] + (["--json"] * json_out)
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        return json.loads(out) if json_out else out

    table = bench(args.model, 1, json_out=False)
    also = {os.path.basename(p): p for p in args.also}
    twins.update(also)
    ours = {f"{dtype}_{t}t": bench(m, t) for dtype, m in twins.items() for t in (1, 2)}
    peak = json.loads(subprocess.run([args.hydra_rt, "bench", "--peak", "--json"], check=True,
                                     capture_output=True, text=True).stdout)["peak"]
    config = read_blob(args.model)[0]
    flops = conv_flops(config)
    cams = config["cameras"]
    progress("conv kernels")
    rates = conv_kernel_rates((cams[0]["crop_height"], cams[0]["crop_width"]) if cams else None,
                              peak["fma_gflops"])
    # Exit 1 (a flipped decision, as int8 gives on sensitive models) still prints the errors.
    run = subprocess.run([args.hydra_rt, "check", int8_model, args.reference, "--atol", "1"],
                         capture_output=True, text=True)
    if run.returncode not in (0, 1):
        raise subprocess.CalledProcessError(run.returncode, run.args, run.stdout, run.stderr)
    check = run.stdout
    int8_decisions = [" ".join(m.group(0).split()) for m in
                      re.finditer(r"^(mode|gmm choice)\s+\d+/\d+ ticks agree", check, re.M)]
    int8_error = {m.group(1): float(m.group(2))
                  for m in re.finditer(r"^(\w+)\s+([0-9.e+-]+)\s", check, re.M)}
    progress("PyTorch peers")
    peers = {t: json.loads(subprocess.run(
        [sys.executable, os.path.join(REPO, "bench", "pytorch_peer.py"), args.model,
         args.reference, "--ticks", str(max(50, args.ticks // 2)), "--threads", str(t), "--json"],
        check=True, capture_output=True, text=True).stdout) for t in (1, 2)}
    peer = peers[1]
    def threads_text(key):
        name, t = key.rsplit("_", 1)
        return f"{name}, {t[0]} thread{'s' * (t != '1t')}"

    rows = [(f"hydra-rt {threads_text(k)}", v["tick_ms"], v["peak_rss_kib"] / 1024)
            for k, v in ours.items()]
    rows += [("PyTorch eager, 1 thread", peer["eager"], None)]
    for t, p in peers.items():
        threads = f"{t} thread{'s' * (t > 1)}"
        rows += [(f"PyTorch jit+optimize_for_inference, {threads}", p["jit_ofi"], None),
                 (f"PyTorch quantize_dynamic+jit+ofi, {threads}", p["dynamic_int8_jit_ofi"], None)]
    report = {"hydra_rt": ours, "hydra_rt_int8_error": int8_error,
              "hydra_rt_int8_decisions": int8_decisions,
              "pytorch": peers,
              "peak": peak, "conv_gflop_per_tick": flops / 1e9,
              "conv_kernels": {kind: [{"conv": c, "gflops": g, "share_of_fma_peak": f}
                                      for c, g, f in r] for kind, r in rates.items()}}
    ratios = [("hydra-rt fp32 1T / PyTorch jit+ofi 1T", ours["fp32_1t"], peer["jit_ofi"]),
              ("hydra-rt fp32 2T / PyTorch jit+ofi 2T", ours["fp32_2t"], peers[2]["jit_ofi"]),
              ("hydra-rt int8 1T / PyTorch quantize_dynamic 1T", ours["int8_1t"],
               peer["dynamic_int8_jit_ofi"]),
              ("hydra-rt int8 2T / PyTorch quantize_dynamic 2T", ours["int8_2t"],
               peers[2]["dynamic_int8_jit_ofi"]),
              ("hydra-rt fp32 2T / hydra-rt fp32 1T", ours["fp32_2t"], ours["fp32_1t"]["tick_ms"]),
              ("hydra-rt int8 2T / hydra-rt int8 1T", ours["int8_2t"], ours["int8_1t"]["tick_ms"])]
    for name in (["bf16"] if bf16 else []) + list(also):
        ratios += [(f"hydra-rt {name} {t}T / hydra-rt fp32 {t}T", ours[f"{name}_{t}t"],
                    ours[f"fp32_{t}t"]["tick_ms"]) for t in (1, 2)]
    if args.ort:
        progress("ONNX Runtime peer")
        ort = json.loads(subprocess.run(
            [sys.executable, os.path.join(REPO, "bench", "ort", "peer.py"), args.model,
             args.reference, "--ticks", str(args.ticks), "--json"],
            check=True, stdout=subprocess.PIPE, text=True).stdout)
        report["ort"] = ort
        for key in ORT_RUNS:
            dtype, threads = key.split("_")
            rows.append((f"ONNX Runtime {threads_text(key)}",
                         ort[key]["tick_ms"], ort[key]["peak_rss_mb"]))
            ratios.append((f"hydra-rt {dtype} {threads.upper()} / ORT {dtype} {threads.upper()}",
                           ours[key], ort[key]["tick_ms"]))
        ratios += [(f"hydra-rt bf16 {t}T / ORT fp32 {t}T", ours[f"bf16_{t}t"],
                    ort[f"fp32_{t}t"]["tick_ms"]) for t in (1, 2) if bf16]
        ratios += [(f"hydra-rt {name} {t}T / ORT int8 {t}T", ours[f"{name}_{t}t"],
                    ort[f"int8_{t}t"]["tick_ms"]) for name in also for t in (1, 2)]
    if args.json:
        print(json.dumps(report))
        return 0
    print(table)
    print(f"PyTorch {peer['torch']}, BLAS: {peer['blas']}")
    if args.ort:
        print(ort_summary(report["ort"]))
    print(f"conv work {flops / 1e9:.2f} GFLOP per tick; peaks (1 thread): fp32 FMA "
          f"{peak['fma_gflops']:.0f} GFLOP/s, int8 GEMM {peak['int8_gemm_gops']:.0f} GOP/s")
    for key, top in (("fp32_1t", peak["fma_gflops"]), ("int8_1t", peak["int8_gemm_gops"])):
        enc = sum(v["median"] for k, v in ours[key]["stages"].items() if k.startswith("encoder"))
        rate = flops / (enc * 1e-3) / 1e9
        print(f"  hydra-rt {key.replace('_1t', '')} encoders, 1 thread: {enc:.2f} ms = "
              f"{rate:.0f} G(FL)OP/s, {100 * rate / top:.0f}% of that peak" +
              (" (direct-conv FLOPs; Winograd convs do fewer)" * (key == "fp32_1t")))
    for kind, what in (("conv", "fp32 direct conv"), ("winograd", "fp32 Winograd (direct FLOPs)")):
        if rates.get(kind):
            print(f"  {what} per encoder shape (conv_kernels_bench, 1 thread): " +
                  ", ".join(f"{c} {100 * f:.0f}%" for c, _, f in rates[kind]) +
                  " of the FMA peak")
    print("hydra-rt int8 vs float PyTorch on the reference ticks, max abs: " +
          ", ".join(f"{k} {v:.2g}" for k, v in int8_error.items()) +
          "".join(f"; {d}" for d in int8_decisions))
    print(f"{'runtime':48s} {'median_ms':>10s} {'p99_ms':>10s} {'peak_rss_MB':>12s}")
    for name, t, rss in rows:
        rss_text = f"{rss:12.0f}" if rss is not None else f"{'-':>12s}"
        print(f"{name:48s} {t['median']:10.3f} {t['p99']:10.3f} {rss_text}")
    print(f"\n{'ratio of median ticks (< 1: the first is faster)':48s} {'ratio':>10s}")
    for name, a, b in ratios:
        a_ms = a["tick_ms"]["median"] if "tick_ms" in a else a["median"]
        print(f"{name:48s} {a_ms / b['median']:10.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
