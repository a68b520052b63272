"""The sensitive fixtures (issue 11) are sensitive: int8 everywhere (what
`--dtype int8` stored before mixed precision) loses decisions on them
against the float PyTorch policy, while f32 keeps every one."""
import numpy as np
import pytest
import torch

from exporter.accuracy import measure
from exporter.export import export_policy
from exporter.runtime_cli import run_episode
from hydra_cli import needs_hydra_rt

pytestmark = needs_hydra_rt
DECISION = {"authors_real": "mode", "robomimic_gmm": "gmm_component"}


@pytest.mark.parametrize("name", sorted(DECISION))
def test_fixture_has_small_margins_and_broad_keypoint_maps(sensitive, name):
    fx = sensitive(name)
    logits = fx.reference["mode_logits" if DECISION[name] == "mode" else "gmm_logits"]
    top = np.sort(logits, axis=-1)
    margins = top[:, -1] - top[:, -2]
    assert 1e-3 < margins.min() < 0.05, margins.min()
    assert len(np.unique(logits.argmax(-1))) >= 2  # the decision changes over the episode
    enc, cam = fx.policy.encoders[0], fx.policy.cfg.cameras[0]
    from models.policy import preprocess_frames
    x = preprocess_frames(torch.from_numpy(fx.obs[cam.name]), cam, fx.policy.cfg.image_scale,
                          False, False)
    with torch.no_grad():
        att = torch.softmax(enc.keypoints.conv(enc.trunk(x)).flatten(2), -1)
    assert att.max(-1).values.mean() < 0.5  # keypoint maps are not sharply peaked


@pytest.mark.parametrize("name", sorted(DECISION))
def test_int8_everywhere_flips_a_decision_f32_keeps_them(sensitive, tmp_path, name):
    fx = sensitive(name)
    for label, spec in (("f32", ""), ("int8 everywhere", "conv=int8,linear=int8")):
        blob = tmp_path / "m.hblob"
        export_policy(fx.policy, blob, precision=spec)
        table = measure(fx.reference, run_episode(blob, fx.episode))
        decision = table["decisions"][DECISION[name]]
        print(name, label, table["max_abs_error"], decision)
        if label == "f32":
            assert decision["flipped_ticks"] == [] and decision["smallest_headroom"] > 100
            assert table["max_abs_error"]["action"] < 1e-4
        else:
            assert decision["flipped_ticks"], decision
