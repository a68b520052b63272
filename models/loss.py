"""The HYDRA loss (Sec. 4.2):  L = L_a + beta * L_m.

    alpha_m = m * gamma + (1 - m) * (1 - gamma)             weight of the waypoint term
    L_a     = mean[(1 - alpha_m) * l_action + alpha_m * l_waypoint]
    L_m     = mean[-(p log pi(m=1) + (1 - p) log pi(m=0))]    p = (smoothed) mode label

l_action is the squared error averaged over action dims (deterministic head)
or the GMM negative log-likelihood; l_waypoint is the squared error of the
z-scored waypoint. Both compare normalized values (models/datasets/sequences.py:
actions min-max to [-1, 1] per dim, waypoints z-scored, with statistics of the
training split), so no dim outweighs another by its units: on raw actions the
0/1 gripper carried over 99% of the action variance and dpos (mm) almost none.
Means run over the valid (mask = 1) steps of the B x H batch.

The weights are the paper's (Sec. 4.2, App. C hyperparameter table), kept as
they are: gamma = 0.5 (mode-agnostic, "consistently the best" in its ablation)
and beta = 0.01 (0.1 on ToolHang); models/train.py's defaults.
A policy without mode and waypoint heads (BC-RNN) trains on L = mean(l_action).
The authors' code applies cross-entropy to softmax probabilities; this uses
the logits (a proper log-likelihood; the argmax it learns is the same).
"""
import torch
import torch.distributions as D


def action_nll(out, actions):
    """Per-step action loss [B, T] of normalized actions."""
    if "gmm_logits" in out:
        comp = D.Independent(D.Normal(out["gmm_means_normalized"], out["gmm_scales"]), 1)
        mix = D.MixtureSameFamily(D.Categorical(logits=out["gmm_logits"]), comp)
        return -mix.log_prob(actions)
    return ((out["action_normalized"] - actions) ** 2).mean(dim=-1)


def masked_mean(x, mask):
    return (x * mask).sum() / mask.sum().clamp(min=1.0)


def hydra_loss(out, batch, gamma=0.5, beta=0.01):
    """out: the policy's outputs; batch: 'actions_normalized' [B,T,A], 'modes' [B,T] (0/1),
    'mode_targets' [B,T], 'waypoints_normalized' [B,T,W], 'mask' [B,T].

    Returns (loss, parts) where parts holds the unweighted mean terms."""
    mask = batch["mask"]
    l_action = action_nll(out, batch["actions_normalized"])
    parts = {"action": masked_mean(l_action, mask)}
    if "waypoint_normalized" not in out and "mode_logits" not in out:
        parts["total"] = parts["action"]
        return parts["total"], parts
    if "waypoint_normalized" not in out or "mode_logits" not in out:
        raise ValueError("a HYDRA policy needs both the mode head and SparseNet")
    m = batch["modes"]
    alpha = m * gamma + (1 - m) * (1 - gamma)
    l_waypoint = ((out["waypoint_normalized"] - batch["waypoints_normalized"]) ** 2).mean(dim=-1)
    log_p = torch.log_softmax(out["mode_logits"], dim=-1)
    p = batch["mode_targets"]
    l_mode = -(p * log_p[..., 1] + (1 - p) * log_p[..., 0])
    loss_a = masked_mean((1 - alpha) * l_action + alpha * l_waypoint, mask)
    loss_m = masked_mean(l_mode, mask)
    parts.update(waypoint=masked_mean(l_waypoint, mask), mode=loss_m, total=loss_a + beta * loss_m)
    return parts["total"], parts
