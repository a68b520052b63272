"""Counts what ONNX Runtime made of a QDQ graph, from its saved optimized graph.

usage: python3 bench/ort/count_fused.py OPTIMIZED.onnx [--json]

Prints the fused int8 nodes (QLinearConv, QGemm, QLinearMatMul, QLinearAdd,
any domain) and the float Conv / Gemm / MatMul nodes still fed by a
DequantizeLinear, i.e. QDQ pairs ORT did not fuse."""
import argparse
import collections
import json
import sys

import onnx

FUSED = ("QLinearConv", "QGemm", "QLinearMatMul", "QLinearAdd")
FLOAT_WEIGHTED = ("Conv", "FusedConv", "NchwcConv", "Gemm", "FusedGemm", "MatMul", "FusedMatMul")


def count_fused(path):
    graph = onnx.load(path, load_external_data=False).graph
    producer = {o: n.op_type for n in graph.node for o in n.output}
    ops = collections.Counter(n.op_type for n in graph.node)
    unfused = collections.Counter(
        n.op_type for n in graph.node if n.op_type in FLOAT_WEIGHTED
        and any(producer.get(i) == "DequantizeLinear" for i in n.input))
    return {"fused": {op: ops[op] for op in FUSED},
            "dequantize_into_float": dict(unfused),
            "float_weighted": {op: ops[op] for op in FLOAT_WEIGHTED if ops[op]},
            "quantize_linear": ops["QuantizeLinear"], "dequantize_linear": ops["DequantizeLinear"]}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("optimized")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    counts = count_fused(args.optimized)
    print(json.dumps(counts, indent=None if args.json else 1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
