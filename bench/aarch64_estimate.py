"""Instruction mix of the aarch64 conv kernels' inner loops, and what it
implies for a 4-core Cortex-A76 at 2.4 GHz. An estimate, not a measurement:
no aarch64 board is here, and the kernels run only under qemu.

  /usr/bin/python3 bench/aarch64_estimate.py [BUILD_DIR]   (default build-aarch64,
                                                            made by scripts/aarch64_test.sh)

For each kernel the object file is disassembled (aarch64-linux-gnu-objdump)
and its innermost loops found (a backward branch whose body holds no other
loop); the widest tile's loop, the one with the multiply-accumulate
instructions of one step of that tile, is reported: its instructions, the
multiply-accumulate ones and their share, loads, and stack accesses (spills). The Cortex-A76 model (Arm Cortex-A76 Software
Optimization Guide): 4 instructions decoded a cycle, two 128-bit ASIMD
pipes (FMLA, SDOT: 2 a cycle), two load pipes. A loop iteration then takes
max(MACs / 2, instructions / 4, loads / 2) cycles. The tick estimate spreads
every conv's multiply-accumulates of two 216x288 (or 84x84) cameras over 4
cores at that rate: perfect scaling, no borders, tails or memory stalls, and
direct convs only (the fp32 trunk's Winograd convs do fewer multiplies), so it
is a floor on the conv time, not a forecast. BFMMLA and USMMLA do not exist on
the A76 (ARMv8.2); for them the same model is applied to a hypothetical ARMv8.6
core of the same width, said so in the output."""
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from bench.conv_flops import conv_flops  # noqa: E402

GHZ, CORES, DECODE, SIMD_PIPES, LOAD_PIPES = 2.4, 4, 4, 2, 2
# (object, multiply-accumulate mnemonic and operand pattern, MACs per instruction,
#  its instructions in one step of the widest tile, name, on the A76)
KERNELS = [
    ("conv2d_direct.cc.o", ("fmla", r"\.4s"), 4, 20, "fp32 direct conv, 5 px x 4 q", True),
    ("conv2d_f16_neon.cc.o", ("fmla", r"\.8h"), 8, 128, "f16 conv, 8 px x 16 ch x 8 values", True),
    ("gemm_u8s8_dot.cc.o", ("sdot", r""), 16, 64, "int8 im2col GEMM (SDOT), 8 x 8 x 16", True),
    ("conv2d_bf16_mmla.cc.o", ("bfmmla", r""), 16, 16, "bf16 conv (BFMMLA), 4 px x 16 ch x 4 values",
     False),
    ("conv2d_int8_mmla.cc.o", ("usmmla", r""), 32, 16, "int8 direct conv (USMMLA), 4 px x 16 ch",
     False),
]
LINE = re.compile(r"\s+([0-9a-f]+):\s+(\S+)\s*(.*)")
BRANCH = re.compile(r"([0-9a-f]+) <")


def instructions(obj):
    text = subprocess.run(["aarch64-linux-gnu-objdump", "-d", "--no-show-raw-insn", obj],
                          check=True, capture_output=True, text=True).stdout
    out = []
    for line in text.splitlines():
        if not line.strip():
            out.append(None)  # function boundary
            continue
        m = LINE.match(line)
        if m:
            out.append((int(m.group(1), 16), m.group(2), m.group(3)))
    return out


def innermost_loops(ins):
    """[(first, last)] index ranges of backward branches that contain no other."""
    loops = []
    start = 0
    for i, item in enumerate(ins + [None]):
        if item is None:
            where = {a[0]: j for j, a in enumerate(ins[start:i], start)}
            for j in range(start, i):
                addr, op, args = ins[j]
                if op.startswith("b.") or op in ("b", "cbz", "cbnz", "tbz", "tbnz"):
                    m = BRANCH.search(args)
                    if m and int(m.group(1), 16) < addr and int(m.group(1), 16) in where:
                        loops.append((where[int(m.group(1), 16)], j))
            start = i + 1
    return [(a, b) for a, b in loops if not any(a <= c and d <= b and (c, d) != (a, b)
                                                for c, d in loops)]


def tile_loop(obj, mac, step_macs):
    """The first innermost loop of `obj` with step_macs `mac` instructions, or None."""
    ins = instructions(obj)
    mnemonic, operands = mac
    for a, b in innermost_loops(ins):
        body = ins[a:b + 1]
        macs = sum(1 for _, op, args in body if op == mnemonic and re.search(operands, args))
        if macs == step_macs:
            return {"instructions": len(body), "macs": macs,
                    "loads": sum(1 for _, op, _ in body if op.startswith("ld")),
                    "stack": sum(1 for _, _, args in body if "[sp" in args)}
    return None


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else "build-aarch64"
    objects = {}
    for root, _, files in os.walk(build):
        for f in files:
            objects.setdefault(f, os.path.join(root, f))
    tick_macs = {size: conv_flops({"cameras": [{"crop_height": h, "crop_width": w}] * 2,
                                   "num_keypoints": 32}) // 2
                 for size, (h, w) in {"216x288": (216, 288), "84x84": (84, 84)}.items()}
    print(f"ESTIMATE (no board timed): Cortex-A76 model, {CORES} cores at {GHZ} GHz; conv work of "
          f"two cameras: 216x288 {tick_macs['216x288'] / 1e9:.2f} GMAC, "
          f"84x84 {tick_macs['84x84'] / 1e9:.3f} GMAC a tick")
    print(f"{'kernel (tile)':44s} {'loop':>4s} {'MAC':>4s} {'share':>5s} {'loads':>5s} "
          f"{'spills':>6s} {'bound':>6s} {'MAC/cyc':>7s} {'216x288 ms':>10s} {'84x84 ms':>8s}")
    for obj, mac, per, step_macs, name, on_a76 in KERNELS:
        if obj not in objects:
            sys.exit(f"aarch64_estimate: {obj} not under {build} (run scripts/aarch64_test.sh first)")
        loop = tile_loop(objects[obj], mac, step_macs)
        if loop is None:
            sys.exit(f"aarch64_estimate: no loop of {step_macs} {mac[0]} in {obj}")
        cycles = {"simd": loop["macs"] / SIMD_PIPES, "decode": loop["instructions"] / DECODE,
                  "loads": loop["loads"] / LOAD_PIPES}
        bound = max(cycles, key=cycles.get)
        rate = loop["macs"] * per / cycles[bound]  # MACs per cycle and core
        ms = {k: v / (rate * CORES * GHZ * 1e9) * 1e3 for k, v in tick_macs.items()}
        print(f"{name:44s} {loop['instructions']:4d} {loop['macs']:4d} "
              f"{loop['macs'] / loop['instructions']:5.0%} {loop['loads']:5d} {loop['stack']:6d} "
              f"{bound:>6s} {rate:7.1f} {ms['216x288']:10.1f} {ms['84x84']:8.2f}"
              + ("" if on_a76 else "  (not on the A76: a hypothetical ARMv8.6 core of its width)"))


if __name__ == "__main__":
    main()
