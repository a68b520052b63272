"""robomimic BC-RNN .pth import: layout, eval semantics, C++ parity, clear errors."""
import json

import numpy as np
import pytest
import torch
import torch.nn as nn
import torch.nn.functional as F
import torchvision

from exporter.blob_format import read_blob
from exporter.import_robomimic import expected_shapes, import_robomimic
from exporter.reference import random_inputs, record
from hydra_cli import hydra_rt, needs_hydra_rt
from import_parity import export_and_check, run_reference_episode
from synthetic_checkpoints import key_list, robomimic_checkpoint

torch.set_num_threads(1)


@pytest.fixture(scope="module", params=[False, True], ids=["deterministic", "gmm"])
def checkpoint(request, tmp_path_factory):
    path = tmp_path_factory.mktemp("rm") / "model.pth"
    ckpt = robomimic_checkpoint(path, gmm=request.param, seed=5, temperature=0.8)
    return path, ckpt


def test_expected_layout_is_exactly_the_upstream_key_list(checkpoint):
    path, ckpt = checkpoint
    gmm = json.loads(ckpt["config"])["algo"]["gmm"]["enabled"]
    spec = key_list("robomimic_bc_rnn_gmm_keys" if gmm else "robomimic_bc_rnn_keys")
    policy = import_robomimic(path)
    expected, pairs = expected_shapes(policy)
    assert expected == {k: tuple(s) for k, s, _ in spec["state_dict"]}
    assert sorted(pairs) == sorted(map(tuple, spec["aliased_state_dict_entries"]))
    cfg = policy.cfg
    assert cfg.feature_order == spec["obs_key_concat_order"]
    assert [c.crop_offset for c in cfg.cameras] == [(4, 4), (4, 4)]
    assert cfg.image_scale == pytest.approx(1 / 255) and not cfg.shared_trunk
    assert cfg.keypoint_temperature == pytest.approx(0.8)
    assert cfg.action_head == ("gmm" if gmm else "deterministic")


def robomimic_forward(ckpt, obs):
    """robomimic's rollout (RolloutPolicy.__call__ over the eval forward) written directly
    from the checkpoint: low-dim observations normalized (x - offset) / scale in float32,
    the action split by train.action_keys and unnormalized scale * a + offset in numpy
    (the stats as float64 arrays, as policy_from_checkpoint restores them)."""
    cfg = json.loads(ckpt["config"])
    obs_stats = ckpt.get("obs_normalization_stats")
    action_stats = ckpt.get("action_normalization_stats")
    state = {k[len("policy."):]: v for k, v in ckpt["model"]["nets"].items()}
    mods = cfg["observation"]["modalities"]["obs"]
    keys = sorted(mods["rgb"] + mods["low_dim"])
    crop = cfg["observation"]["encoder"]["rgb"]["obs_randomizer_kwargs"]["crop_height"]
    rnn, gmm = cfg["algo"]["rnn"], cfg["algo"]["gmm"]["enabled"]

    def sub(prefix):
        return {k[len(prefix):]: v for k, v in state.items() if k.startswith(prefix)}

    trunks = {}
    for cam in mods["rgb"]:
        trunks[cam] = nn.Sequential(*list(torchvision.models.resnet18().children())[:-2])
        trunks[cam].load_state_dict(sub(f"nets.encoder.nets.obs.obs_nets.{cam}.nets.0.nets."))
        trunks[cam].eval()
    lstm = nn.LSTM(state["nets.rnn.nets.weight_ih_l0"].shape[1], rnn["hidden_dim"],
                   rnn["num_layers"], batch_first=True)
    lstm.load_state_dict(sub("nets.rnn.nets."))
    head = sub("nets.rnn.per_step_net.nets.")
    rows, hidden = [], None
    with torch.no_grad():
        for t in range(len(obs[keys[0]])):
            if t % rnn["horizon"] == 0:
                hidden = None
            feats = []
            for k in keys:
                if k not in trunks:
                    x = torch.from_numpy(obs[k][t]).float()
                    if obs_stats is not None:
                        x = (x - torch.tensor(obs_stats[k]["offset"], dtype=torch.float32)[0]) \
                            / torch.tensor(obs_stats[k]["scale"], dtype=torch.float32)[0]
                    feats.append(x[None])
                    continue
                x = (torch.from_numpy(obs[k][t]).float() / 255.0).clamp(0, 1).permute(2, 0, 1)
                o = (x.shape[1] - crop) // 2
                f = trunks[k](x[None, :, o:o + crop, o:o + crop])
                p = sub(f"nets.encoder.nets.obs.obs_nets.{k}.nets.")
                att = torch.softmax(F.conv2d(f, p["1.nets.weight"], p["1.nets.bias"]).flatten(2)
                                    / p["1.temperature"], dim=-1)
                xy = torch.stack([(att * p["1.pos_x"]).sum(-1), (att * p["1.pos_y"]).sum(-1)], -1)
                feats.append(torch.relu(F.linear(xy.flatten(1), p["3.weight"], p["3.bias"])))
            y, hidden = lstm(torch.cat(feats, -1)[None], hidden)
            y = y[0, 0]
            if gmm:
                means = torch.tanh(F.linear(y, head["mean.weight"], head["mean.bias"])).view(5, -1)
                logits = F.linear(y, head["logits.weight"], head["logits.bias"])
                row = {"action": means[logits.argmax()].numpy(), "gmm_logits": logits.numpy(),
                       "gmm_means": np.stack([unnormalize(m.numpy(), cfg, action_stats)
                                              for m in means])}
            else:
                row = {"action": torch.tanh(F.linear(y, head["action.weight"],
                                                     head["action.bias"])).numpy()}
            row["action"] = unnormalize(row["action"], cfg, action_stats)
            rows.append(row)
    return {k: np.stack([r[k] for r in rows]) for k in rows[0]}


def unnormalize(ac, cfg, stats):
    """RolloutPolicy's action unnormalization of one action vector."""
    if stats is None:
        return ac
    parts, start = [], 0
    for key in cfg["train"]["action_keys"]:
        offset, scale = np.array(stats[key]["offset"]), np.array(stats[key]["scale"])
        end = start + offset.shape[1]
        parts.append(ac[start:end] * scale[0] + offset[0])
        start = end
    return np.concatenate(parts)


def test_import_reproduces_robomimic_eval_forward(checkpoint):
    path, ckpt = checkpoint
    policy = import_robomimic(path)
    inputs = random_inputs(policy.cfg, 12, seed=1)
    ours, theirs = record(policy, inputs), robomimic_forward(ckpt, inputs)
    assert set(theirs) <= set(ours)
    for k in theirs:
        np.testing.assert_allclose(ours[k], theirs[k], atol=1e-5, err_msg=k)
    assert np.ptp(ours["action"], axis=0).max() > 1e-3  # outputs depend on the inputs


@needs_hydra_rt
def test_imported_policy_runs_in_hydra_rt_within_1e4(checkpoint, tmp_path):
    path, ckpt = checkpoint
    blob, ref, errors, out = export_and_check(tmp_path, "--from", "robomimic", path)
    assert errors["action"] <= 1e-4, out
    ours, torch_out = run_reference_episode(tmp_path, blob, ref)
    np.testing.assert_allclose(ours["action"], torch_out["action"], atol=1e-4)
    if "gmm_logits" in errors:
        assert errors["gmm_logits"] <= 1e-4 and errors["gmm_means"] <= 1e-4, out
        assert ours["gmm_means"].shape == (12, 5, 7) and ours["gmm_logits"].shape == (12, 5)
        np.testing.assert_array_equal(ours["gmm_logits"].argmax(-1),
                                      torch_out["gmm_logits"].argmax(-1))


def _tamper(tmp_path, ckpt, edit):
    nets = dict(ckpt["model"]["nets"])
    edit(nets)
    bad = dict(ckpt, model={"nets": nets})
    path = tmp_path / "bad.pth"
    torch.save(bad, path)
    return path


def test_missing_unexpected_and_misshaped_keys_are_listed_together(checkpoint, tmp_path):
    _, ckpt = checkpoint
    lstm_bias = "policy.nets.rnn.nets.bias_hh_l1"
    feature = "policy.nets.encoder.nets.obs.obs_nets.agentview_image.nets.3.weight"

    def edit(nets):
        del nets[lstm_bias]
        nets["policy.nets.extra.weight"] = torch.zeros(3)
        nets[feature] = torch.zeros(64, 63)

    with pytest.raises(ValueError) as e:
        import_robomimic(_tamper(tmp_path, ckpt, edit))
    msg = str(e.value)
    assert f"missing key {lstm_bias[7:]}" in msg
    assert "unexpected key nets.extra.weight" in msg
    assert f"mis-shaped key {feature[7:]}: [64, 63], expected [64, 64]" in msg


def test_aliases_that_disagree_are_refused(checkpoint, tmp_path):
    _, ckpt = checkpoint
    alias = "policy.nets.rnn.per_step_net.nets." + ("logits.bias" if "policy.nets.decoder.nets."
                                                    "logits.bias" in ckpt["model"]["nets"]
                                                    else "action.bias")

    def edit(nets):
        nets[alias] = nets[alias] + 1.0

    with pytest.raises(ValueError, match="aliased entries hold different values"):
        import_robomimic(_tamper(tmp_path, ckpt, edit))


def test_position_grid_must_match_the_crop(checkpoint, tmp_path):
    _, ckpt = checkpoint
    key = "policy.nets.encoder.nets.obs.obs_nets.robot0_eye_in_hand_image.pool.pos_x"
    alias = key.replace(".pool.", ".nets.1.")

    def edit(nets):
        nets[key] = nets[alias] = nets[key].flip(-1)

    with pytest.raises(ValueError, match="not the 3x3 position grid that a 76x76 crop gives"):
        import_robomimic(_tamper(tmp_path, ckpt, edit))


def test_checkpoint_without_shape_metadata_is_a_clear_error(checkpoint, tmp_path):
    _, ckpt = checkpoint
    bad = {k: v for k, v in ckpt.items() if k != "shape_metadata"}
    torch.save(bad, tmp_path / "bad.pth")
    with pytest.raises(ValueError, match="cannot read model/config/shape_metadata "
                                         r"\(KeyError: 'shape_metadata'\)"):
        import_robomimic(tmp_path / "bad.pth")


LOW_DIMS = {"robot0_eef_pos": 3, "robot0_eef_quat": 4, "robot0_gripper_qpos": 2}
# Two action keys, as robomimic's action_keys / action_config split an action vector.
TWO_KEYS = {"action/eef_pos": {"normalization": "min_max"},
            "action/rest": {"normalization": "gaussian"}}


def random_stats(dims, seed):
    """{key: (offset, scale)} of robot-unit magnitudes (scales 0.01 .. 0.5)."""
    g = np.random.default_rng(seed)
    return {k: (g.normal(0.0, 0.3, d), g.uniform(0.01, 0.5, d)) for k, d in dims.items()}


@pytest.fixture(scope="module", params=["images_two_action_keys", "low_dim_obs_and_gmm"])
def normalized(request, tmp_path_factory):
    """Normalized checkpoints: an image policy whose actions are normalized under two
    action keys; a low-dim GMM policy with observation and action statistics."""
    path = tmp_path_factory.mktemp("rm_norm") / "model.pth"
    if request.param == "images_two_action_keys":
        ckpt = robomimic_checkpoint(path, gmm=False, seed=7,
                                    action_stats=random_stats({"action/eef_pos": 3,
                                                               "action/rest": 4}, 1),
                                    action_config=TWO_KEYS)
    else:
        ckpt = robomimic_checkpoint(path, gmm=True, seed=8, images=False,
                                    obs_stats=random_stats(LOW_DIMS, 2),
                                    action_stats=random_stats({"actions": 7}, 3),
                                    action_config={"actions": {"normalization": "gaussian"}})
    return path, ckpt


def test_normalized_checkpoint_matches_robomimics_rollout_in_robot_units(normalized):
    path, ckpt = normalized
    policy = import_robomimic(path)
    cfg = policy.cfg
    action = ckpt["action_normalization_stats"]
    want = np.concatenate([np.float32(action[k]["scale"][0]) for k in json.loads(
        ckpt["config"])["train"]["action_keys"]])
    np.testing.assert_array_equal(cfg.action_normalization["scale"], want)
    assert sorted(cfg.input_normalization) == \
        (sorted(LOW_DIMS) if "obs_normalization_stats" in ckpt else [])
    inputs = random_inputs(cfg, 12, seed=1)
    ours, theirs = record(policy, inputs), robomimic_forward(ckpt, inputs)
    for k in theirs:
        np.testing.assert_allclose(ours[k], theirs[k], atol=1e-5, err_msg=k)
    # The statistics matter: without them the same weights act quite differently.
    raw = robomimic_forward(dict(ckpt, obs_normalization_stats=None,
                                 action_normalization_stats=None), inputs)
    assert np.abs(theirs["action"] - raw["action"]).min(axis=0).max() > 0.05
    assert np.ptp(theirs["action"], axis=0).min() > 1e-4  # and depend on the inputs


@needs_hydra_rt
def test_normalized_checkpoint_in_hydra_rt_matches_the_rollout_to_1e4(normalized, tmp_path):
    path, ckpt = normalized
    blob, ref, errors, out = export_and_check(tmp_path, "--from", "robomimic", path)
    ours, torch_out = run_reference_episode(tmp_path, blob, ref)
    _, tensors = read_blob(ref)
    theirs = robomimic_forward(ckpt, {k[4:]: np.array(v) for k, v in tensors.items()
                                      if k.startswith("obs.")})
    for k in theirs:
        np.testing.assert_allclose(ours[k], theirs[k], atol=1e-4, err_msg=k)
    r = hydra_rt("inspect", blob)
    assert r.returncode == 0, r.stderr
    assert "output action: offset [" in r.stdout
    assert ("input robot0_eef_pos: offset [" in r.stdout) == ("obs_normalization_stats" in ckpt)


def test_image_observation_statistics_are_refused_in_one_line(tmp_path):
    path = tmp_path / "model.pth"
    robomimic_checkpoint(path, gmm=False, obs_stats=random_stats(
        dict(LOW_DIMS, agentview_image=3 * 84 * 84, robot0_eye_in_hand_image=3 * 84 * 84), 4))
    with pytest.raises(ValueError) as e:
        import_robomimic(path)
    msg = str(e.value)
    assert "\n" not in msg and "agentview_image" in msg
    assert "robomimic's own rollout fails" in msg and "CHW" in msg and "HWC" in msg


def test_rot_6d_actions_and_bad_scales_are_refused_naming_them(tmp_path):
    path = tmp_path / "model.pth"
    robomimic_checkpoint(path, gmm=False, action_stats=random_stats({"actions": 7}, 5),
                         action_config={"actions": {"normalization": "min_max",
                                                    "format": "rot_6d"}})
    with pytest.raises(ValueError, match="action key 'actions' has format rot_6d"):
        import_robomimic(path)
    stats = random_stats(LOW_DIMS, 6)
    stats["robot0_eef_quat"][1][2] = 0.0
    robomimic_checkpoint(path, gmm=False, images=False, obs_stats=stats)
    with pytest.raises(ValueError, match=r"input_normalization.robot0_eef_quat.scale\[2\] is 0.0"):
        import_robomimic(path)


def test_identity_action_statistics_add_no_map(tmp_path):
    """robomimic's train.py saves action statistics even for "normalization": None (scale 1,
    offset 0): such a checkpoint imports as before, with no map to run."""
    path = tmp_path / "model.pth"
    robomimic_checkpoint(path, gmm=False, action_stats={"actions": (np.zeros(7), np.ones(7))})
    cfg = import_robomimic(path).cfg
    assert cfg.action_normalization is None and cfg.input_normalization == {}
