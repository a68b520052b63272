"""Exports the seeded random blobs + references the C++ tests load.

usage: python3 tests/make_fixtures.py OUT_DIR"""
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)

import numpy as np  # noqa: E402
import torch  # noqa: E402

from exporter.export import export_policy  # noqa: E402
from models.config import ModelConfig, affine_map  # noqa: E402
from models.policy import random_policy  # noqa: E402

def normalized_low_dim():
    """low_dim with a GMM head and every normalization map (random_policy adds the waypoint's)."""
    cfg = ModelConfig.preset("low_dim")
    cfg.action_head = "gmm"
    g = np.random.default_rng(7)
    stats = lambda n: affine_map(g.normal(0.0, 0.3, n), g.uniform(0.05, 2.0, n))
    cfg.input_normalization = {d.name: stats(d.dim) for d in cfg.low_dim}
    cfg.action_normalization = stats(cfg.action_dim)
    return cfg.validate()


FIXTURES = {
    "low_dim": lambda: ModelConfig.preset("low_dim"),
    "low_dim_normalized": normalized_low_dim,
    "small_two_camera": lambda: ModelConfig.from_json(
        open(os.path.join(REPO, "tests/fixtures/small_two_camera.json")).read()),
    "small_gmm": lambda: ModelConfig.from_json(
        open(os.path.join(REPO, "tests/fixtures/small_gmm.json")).read()),
    # A few KB: the corruption sweep loads thousands of damaged copies.
    "tiny": lambda: ModelConfig.from_json(
        open(os.path.join(REPO, "tests/fixtures/tiny.json")).read()),
}


TICKS = {"tiny": 6}

# Quantized twins: the same policies with f16 / int8 / bf16 / int16 / mixed
# weights (exporter/quantize.py); _int8 is int8 everywhere (the int8
# Linear/LSTM kernels), _bf16 bf16 compute convs (rest f32), _int16 the int16
# stem (rest f32), _mixed one of each precision across its groups.
QUANTIZED = ("small_two_camera", "small_gmm")
PRECISIONS = {"f32": ("f32", ""), "f16": ("f16", ""), "int8": ("int8", "linear=int8"),
              "bf16": ("f32", "conv=bf16"), "int16": ("f32", "stem=int16"),
              "mixed": ("f32", "stem=int16,layer1=int8,layer3=int8,lstm=f16,action=int8")}


def main(out_dir):
    torch.set_num_threads(1)
    os.makedirs(out_dir, exist_ok=True)
    for name, make in FIXTURES.items():
        policy = random_policy(make(), seed=3)
        for twin in PRECISIONS if name in QUANTIZED else ("f32",):
            stem = name if twin == "f32" else f"{name}_{twin}"
            dtype, spec = PRECISIONS[twin]
            export_policy(policy, os.path.join(out_dir, stem + ".hblob"),
                          os.path.join(out_dir, stem + ".href"), ticks=TICKS.get(name, 24), seed=5,
                          dtype=dtype, precision=spec)
            print("fixture", stem)


if __name__ == "__main__":
    main(sys.argv[1])
