"""The HYDRA loss against hand-computed values."""
import math

import pytest
import torch

from models.loss import hydra_loss

torch.set_num_threads(1)


def batch(modes, mask=None, mode_targets=None):
    modes = torch.tensor([modes], dtype=torch.float32)
    return {"actions_normalized": torch.tensor([[[1.0, 0.0], [1.0, 3.0]]]),
            "waypoints_normalized": torch.tensor([[[2.0], [5.0]]]),
            "modes": modes,
            "mode_targets": modes if mode_targets is None else torch.tensor([mode_targets]),
            "mask": torch.ones_like(modes) if mask is None else torch.tensor([mask])}


def outputs(mode_logits=None):
    return {"action_normalized": torch.tensor([[[0.0, 0.0], [1.0, 1.0]]],  # l_a = 0.5, 2
                                              requires_grad=True),
            "waypoint_normalized": torch.tensor([[[0.0], [5.0]]], requires_grad=True),  # l_w = 4, 0
            "mode_logits": torch.zeros(1, 2, 2) if mode_logits is None else mode_logits}


def test_mode_weighting_and_mode_cross_entropy():
    loss, parts = hydra_loss(outputs(), batch([0, 1]), gamma=0.25, beta=0.1)
    # step 0 sparse: alpha = 1 - gamma = 0.75 on the waypoint; step 1 dense: alpha = gamma
    loss_a = ((0.25 * 0.5 + 0.75 * 4.0) + (0.75 * 2.0 + 0.25 * 0.0)) / 2
    assert loss.item() == pytest.approx(loss_a + 0.1 * math.log(2.0), rel=1e-6)
    assert parts["action"].item() == pytest.approx(1.25)
    assert parts["waypoint"].item() == pytest.approx(2.0)
    assert parts["mode"].item() == pytest.approx(math.log(2.0), rel=1e-6)


def test_gamma_zero_trains_only_the_current_mode():
    out = outputs()
    loss, _ = hydra_loss(out, batch([0, 1]), gamma=0.0, beta=0.0)
    loss.backward()
    grad = out["action_normalized"].grad
    assert grad[0, 0].abs().sum() == 0 and grad[0, 1].abs().sum() > 0
    assert out["waypoint_normalized"].grad[0, 0].abs().sum() > 0
    assert loss.item() == pytest.approx((4.0 + 2.0) / 2)


def test_mask_and_smoothed_mode_targets():
    logits = torch.tensor([[[0.0, math.log(3.0)], [0.0, 0.0]]])  # step 0: p(dense) = 0.75
    loss, parts = hydra_loss(outputs(logits), batch([1, 1], mask=[1.0, 0.0], mode_targets=[0.5, 1.0]),
                             gamma=0.5, beta=1.0)
    ce = -(0.5 * math.log(0.75) + 0.5 * math.log(0.25))
    assert parts["mode"].item() == pytest.approx(ce, rel=1e-6)
    assert loss.item() == pytest.approx(0.5 * 0.5 + 0.5 * 4.0 + ce, rel=1e-6)


def test_bc_rnn_trains_on_actions_only():
    out = {"action_normalized": outputs()["action_normalized"]}
    loss, parts = hydra_loss(out, batch([1, 1]))
    assert loss.item() == pytest.approx(1.25) and set(parts) == {"action", "total"}
    with pytest.raises(ValueError, match="both the mode head and SparseNet"):
        hydra_loss({"action_normalized": out["action_normalized"],
                    "mode_logits": torch.zeros(1, 2, 2)}, batch([1, 1]))


def test_gmm_negative_log_likelihood():
    means = torch.tensor([[[[0.0, 0.0], [1.0, 1.0]]]])   # B=1, T=1, K=2, A=2
    scales = torch.tensor([[[[1.0, 1.0], [0.5, 0.5]]]])
    logits = torch.tensor([[[0.0, math.log(3.0)]]])       # weights 0.25, 0.75
    a = torch.tensor([[[1.0, 0.0]]])
    out = {"action_normalized": means[:, :, 1], "gmm_means_normalized": means,
           "gmm_scales": scales, "gmm_logits": logits}
    b = {"actions_normalized": a, "mask": torch.ones(1, 1)}

    def normal_pdf(x, mu, s):
        return math.exp(-0.5 * ((x - mu) / s) ** 2) / (s * math.sqrt(2 * math.pi))

    p0 = normal_pdf(1, 0, 1) * normal_pdf(0, 0, 1)
    p1 = normal_pdf(1, 1, 0.5) * normal_pdf(0, 1, 0.5)
    loss, _ = hydra_loss(out, b)
    assert loss.item() == pytest.approx(-math.log(0.25 * p0 + 0.75 * p1), rel=1e-5)
