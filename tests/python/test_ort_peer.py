"""The ONNX Runtime benchmark peer on the small two-camera fixture: the
single-step ONNX graph matches PyTorch, and the int8 QDQ graph has a Q/DQ pair
on every Conv / Gemm that ORT fuses. ORT runs through Node (bench/ort/setup.sh):
Debian 12's python3-onnx is 1.12, which has no onnx.reference evaluator."""
import os
import sys

import numpy as np
import pytest
import torch

from exporter.blob_format import read_blob
from exporter.export import export_policy
from exporter.runtime_cli import REPO
from models.config import ModelConfig
from models.policy import random_policy

onnx = pytest.importorskip("onnx", reason="python3-onnx is not installed "
                           "(scripts/install_deps.sh or bench/ort/setup.sh)")
sys.path.insert(0, os.path.join(REPO, "bench", "ort"))

import ort_node  # noqa: E402
from onnx import numpy_helper  # noqa: E402
from count_fused import count_fused  # noqa: E402
from export_onnx import export_onnx, max_errors, step_outputs  # noqa: E402
from quantize_qdq import WEIGHTED, plan, quantize, quantize_model  # noqa: E402

torch.set_num_threads(1)
needs_ort = pytest.mark.skipif(ort_node.missing() is not None, reason=str(ort_node.missing()))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """(blob, reference, fp32 onnx, StepGraph) of the small two-camera fixture config."""
    d = tmp_path_factory.mktemp("ort")
    fixture = os.path.join(REPO, "tests", "fixtures", "small_two_camera.json")
    cfg = ModelConfig.from_json(open(fixture).read())
    blob, ref, path = d / "m.hblob", d / "m.href", d / "m.onnx"
    export_policy(random_policy(cfg, seed=3), blob, ref, ticks=12, seed=5)
    step = export_onnx(blob, path)
    return blob, ref, path, step


def reference_outputs(ref_path, names):
    _, ref = read_blob(ref_path)
    return {k: ref["out." + k] for k in names}


def test_step_graph_writes_the_lstm_as_gemm_cells(exported):
    _, ref_path, path, step = exported
    config, ref = read_blob(ref_path)
    graph = onnx.load(path).graph
    ops = [n.op_type for n in graph.node]
    assert "LSTM" not in ops and "BatchNormalization" not in ops
    assert ops.count("Conv") == 21 and ops.count("Gemm") == 11  # trunk + keypoints; 2 LSTM + 9 MLP
    assert [i.name for i in graph.input] == step.input_names + ["lstm_h", "lstm_c"]
    assert graph.input[0].type.tensor_type.elem_type == onnx.TensorProto.UINT8
    inputs = {n: ref["obs." + n] for n in config["inputs"]}
    errors = max_errors(step_outputs(step, inputs, config["reset_every"]),
                        reference_outputs(ref_path, step.output_names))
    assert max(errors.values()) <= 1e-5, errors


@needs_ort
def test_onnx_graph_in_ort_matches_pytorch(exported, tmp_path):
    _, ref_path, path, step = exported
    inputs, reset_every = ort_node.write_inputs(ref_path, tmp_path)
    got = ort_node.outputs(path, inputs, reset_every, tmp_path / "out.json")
    errors = max_errors(got, reference_outputs(ref_path, step.output_names))
    assert set(errors) == {"action", "mode_logits", "waypoint"}
    assert max(errors.values()) <= 1e-4, errors


def test_qdq_graph_has_a_pair_on_every_conv_and_gemm(exported):
    """Structure only, so uniform stand-in ranges instead of calibration."""
    _, _, path, _ = exported
    model = onnx.load(path)
    p = plan(model.graph)
    quantize(model, {t: (-1.0, 1.0) for t in p.tensors}, p)
    onnx.checker.check_model(model)
    graph = model.graph
    producer = {o: n for n in graph.node for o in n.output}
    inits = {t.name: numpy_helper.to_array(t) for t in graph.initializer}
    weighted = [n for n in graph.node if n.op_type in WEIGHTED]
    assert len(weighted) == 32
    for n in weighted:
        x, w = (producer[i] for i in n.input[:2])
        assert x.op_type == "DequantizeLinear" and producer[x.input[0]].op_type == "QuantizeLinear"
        assert w.op_type == "DequantizeLinear" and inits[w.input[0]].dtype == np.int8
        channels = inits[w.input[0]].shape[0]  # Conv [O, I, kh, kw]; Gemm transB [N, K]
        assert inits[w.input[1]].shape == (channels,) and not inits[w.input[2]].any()
        if len(n.input) > 2:
            assert inits[producer[n.input[2]].input[0]].dtype == np.int32
    assert not [n for n in graph.node if n.op_type in WEIGHTED and
                any(i in inits and inits[i].dtype == np.float32 for i in n.input)]


@needs_ort
def test_ort_fuses_the_calibrated_qdq_graph_and_int8_tracks_fp32(exported, tmp_path):
    _, ref_path, path, _ = exported
    int8 = tmp_path / "int8.onnx"
    onnx.save(quantize_model(onnx.load(path), ref_path), int8)
    inputs, reset_every = ort_node.write_inputs(ref_path, tmp_path)
    ort_node.run(int8, inputs, reset_every, optimized=tmp_path / "opt.onnx")
    counts = count_fused(tmp_path / "opt.onnx")
    assert counts["fused"]["QLinearConv"] == 21 and counts["fused"]["QGemm"] == 11, counts
    assert counts["dequantize_into_float"] == {} and counts["float_weighted"] == {}, counts
    fp32 = ort_node.outputs(path, inputs, reset_every, tmp_path / "fp32.json")
    q = ort_node.outputs(int8, inputs, reset_every, tmp_path / "int8.json")
    errors = max_errors(q, fp32)
    assert errors["action"] <= 0.05 and errors["waypoint"] <= 0.1, errors
