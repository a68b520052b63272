"""Static int8 QDQ quantization of an fp32 ONNX graph, written with onnx directly.

usage: python3 bench/ort/quantize_qdq.py FP32.onnx REFERENCE.href OUT.onnx

Every Conv / Gemm / MatMul gets int8 weights (symmetric, per output channel),
an int32 bias (scale = input scale x weight scale) and QuantizeLinear ->
DequantizeLinear pairs on its activation input and output: uint8, per tensor,
min/max calibrated by running the fp32 graph in ONNX Runtime over the
reference's recorded ticks. Residual Adds get a quantized output too, MaxPool
keeps its input's parameters, and a Relu right after a quantized Conv, Gemm
or Add is dropped: its output range (min 0, zero point 0) makes the Quantize
clamp instead. That is the layout ORT fuses into QLinearConv / QGemm /
QLinearAdd (check with count_fused.py on ORT's optimized graph)."""
import argparse
import collections
import json
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.dirname(os.path.dirname(HERE)), HERE]

import numpy as np  # noqa: E402
import onnx  # noqa: E402
from onnx import TensorProto, helper, numpy_helper  # noqa: E402

import ort_node  # noqa: E402

WEIGHTED = ("Conv", "Gemm", "MatMul")
# tensors: activations to quantize; shared: MaxPool output -> input whose
# parameters it reuses; dropped: Relu output -> Relu input, for each dropped Relu.
Plan = collections.namedtuple("Plan", "tensors shared dropped")


def _weight_axis(node):
    """Output-channel axis of the weight (input 1) of a WEIGHTED node."""
    if node.op_type == "Conv":
        return 0
    attrs = {a.name: helper.get_attribute_value(a) for a in node.attribute}
    if node.op_type == "Gemm":
        if attrs.get("transA", 0) or (attrs.get("alpha", 1.0), attrs.get("beta", 1.0)) != (1, 1):
            raise ValueError(f"Gemm {node.name}: only transA=0, alpha=beta=1 is quantized")
        return 0 if attrs.get("transB", 0) else 1
    return 1


def plan(graph):
    """Which activations of the fp32 graph get a Q/DQ pair (a Plan)."""
    consumers = {}
    for n in graph.node:
        for i in n.input:
            consumers.setdefault(i, []).append(n)
    weights = {t.name for t in graph.initializer}
    outputs = {o.name for o in graph.output}
    quantized = []
    for n in graph.node:
        if n.op_type in WEIGHTED:
            if n.input[1] not in weights:
                raise ValueError(f"{n.op_type} {n.name}: weight is not an initializer")
            quantized += [n.input[0]] + [o for o in n.output[:1] if o not in outputs]
        elif n.op_type == "Add" and all(i in quantized for i in n.input):
            quantized.append(n.output[0])
    dropped = {n.output[0]: n.input[0] for n in graph.node
               if n.op_type == "Relu" and n.input[0] in quantized
               and len(consumers[n.input[0]]) == 1 and n.input[0] not in outputs}
    after_relu = {src: out for out, src in dropped.items()}
    quantized = [after_relu.get(t, t) for t in quantized]
    shared = {n.output[0]: n.input[0] for n in graph.node
              if n.op_type == "MaxPool" and n.input[0] in quantized}
    return Plan(list(dict.fromkeys(quantized + list(shared))), shared, dropped)


def calibrate(model, names, reference, workdir):
    """{tensor: (min, max)} over the reference ticks, from the fp32 graph in ORT."""
    calib = onnx.ModelProto()
    calib.CopyFrom(model)
    have = {o.name for o in calib.graph.output}
    calib.graph.output.extend(helper.make_tensor_value_info(n, TensorProto.FLOAT, None)
                              for n in names if n not in have)
    path = os.path.join(workdir, "calibration.onnx")
    onnx.save(calib, path)
    inputs, reset_every = ort_node.write_inputs(reference, workdir)
    ranges_path = os.path.join(workdir, "ranges.json")
    ort_node.run(path, inputs, reset_every, ranges=ranges_path)
    with open(ranges_path) as f:
        return {k: tuple(v) for k, v in json.load(f).items()}


def uint8_params(lo, hi):
    """Asymmetric uint8 (scale, zero point) covering [lo, hi] and 0."""
    lo, hi = min(lo, 0.0), max(hi, 0.0)
    scale = (hi - lo) / 255.0 or 1.0
    return np.float32(scale), np.uint8(np.clip(round(-lo / scale), 0, 255))


def per_channel_int8(w, axis):
    """Symmetric int8 weights and their f32 scale per index of `axis`."""
    scale = np.abs(np.moveaxis(w, axis, 0)).reshape(w.shape[axis], -1).max(1) / 127.0
    scale[scale == 0] = 1.0
    shape = [1] * w.ndim
    shape[axis] = -1
    return np.clip(np.round(w / scale.reshape(shape)), -127, 127).astype(np.int8), scale


def quantize(model, ranges, plan_):
    """Rewrites the ModelProto per plan_ with {tensor: (min, max)} ranges; returns it."""
    quantized, shared, dropped = plan_
    graph = model.graph
    inits = {t.name: t for t in graph.initializer}
    new_inits, nodes, scale_of = [], [], {}

    def qparams(t):
        """Names of t's scale and zero point initializers (made on first use)."""
        src = shared.get(t, t)
        if src not in scale_of:
            s, z = uint8_params(*ranges[src])
            new_inits.extend([numpy_helper.from_array(np.array(s), src + "_scale"),
                              numpy_helper.from_array(np.array(z), src + "_zp")])
            scale_of[src] = float(s)
        return src + "_scale", src + "_zp"

    def qdq(t):
        s, z = qparams(t)
        nodes.append(helper.make_node("QuantizeLinear", [t, s, z], [t + "_q"], t + "_Q"))
        nodes.append(helper.make_node("DequantizeLinear", [t + "_q", s, z], [t + "_dq"], t + "_DQ"))

    def dq_constant(name, q, scale, axis):
        new_inits.extend([numpy_helper.from_array(q, name + "_q"),
                          numpy_helper.from_array(scale.astype(np.float32), name + "_scale"),
                          numpy_helper.from_array(np.zeros(scale.shape, q.dtype), name + "_zp")])
        nodes.append(helper.make_node("DequantizeLinear", [name + "_q", name + "_scale",
                                                           name + "_zp"], [name + "_dq"],
                                      name + "_DQ", axis=axis))
        return name + "_dq"

    rename = {src: out for out, src in dropped.items()}
    used = set()
    for t in graph.input:
        if t.name in quantized:
            qdq(t.name)
    for n in graph.node:
        if n.op_type == "Relu" and n.output[0] in dropped:
            continue
        n.output[:] = [rename.get(o, o) for o in n.output]
        activation = n.input[0] if n.input else None
        n.input[:] = [i + "_dq" if i in quantized else i for i in n.input]
        if n.op_type in WEIGHTED:
            axis = _weight_axis(n)
            w_q, w_scale = per_channel_int8(numpy_helper.to_array(inits[n.input[1]]), axis)
            used.add(n.input[1])
            n.input[1] = dq_constant(n.input[1], w_q, w_scale, axis)
            if len(n.input) > 2 and n.input[2]:
                b = numpy_helper.to_array(inits[n.input[2]])
                qparams(activation)
                b_scale = scale_of[shared.get(activation, activation)] * w_scale
                b_q = np.clip(np.round(b / b_scale), -2**31, 2**31 - 1).astype(np.int32)
                used.add(n.input[2])
                n.input[2] = dq_constant(n.input[2], b_q, b_scale, 0)
        nodes.append(n)
        for o in n.output:
            if o in quantized:
                qdq(o)
    inputs_left = {i for n in nodes for i in n.input}
    keep = [t for t in graph.initializer if t.name not in used or t.name in inputs_left]
    del graph.initializer[:]
    graph.initializer.extend(keep + new_inits)
    del graph.node[:]
    graph.node.extend(nodes)
    return model


def quantize_model(model, reference):
    """The QDQ int8 version of an fp32 ModelProto (edited in place), calibrated on `reference`."""
    p = plan(model.graph)
    with tempfile.TemporaryDirectory() as tmp:
        ranges = calibrate(model, p.tensors, reference, tmp)
    return quantize(model, ranges, p)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("reference", help="calibrate on this reference's recorded ticks")
    ap.add_argument("out")
    args = ap.parse_args(argv)
    reason = ort_node.missing()
    if reason:
        print(f"quantize_qdq: calibration runs the graph in ONNX Runtime, but {reason}",
              file=sys.stderr)
        return 2
    model = quantize_model(onnx.load(args.model), args.reference)
    onnx.checker.check_model(model)
    onnx.save(model, args.out)
    ops = [n.op_type for n in model.graph.node]
    print(f"wrote {args.out}: {os.path.getsize(args.out)} bytes, "
          f"{sum(o in WEIGHTED for o in ops)} Conv/Gemm/MatMul quantized, "
          f"{ops.count('QuantizeLinear')} QuantizeLinear, {ops.count('DequantizeLinear')} "
          f"DequantizeLinear, {ops.count('Relu')} Relu left")
    return 0


if __name__ == "__main__":
    sys.exit(main())
