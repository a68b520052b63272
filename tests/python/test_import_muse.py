"""HYDRA authors' (muse) model.pt import: layout, eval semantics, C++ parity, clear errors."""
import json

import numpy as np
import pytest
import torch
import torch.nn as nn
import torch.nn.functional as F
import torchvision

from exporter.import_muse import config_from_state, expected_shapes, import_muse
from exporter.reference import random_inputs, record
from hydra_cli import needs_hydra_rt
from import_parity import export_and_check, run_reference_episode
from synthetic_checkpoints import key_list, muse_checkpoint, muse_facts

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    d = tmp_path_factory.mktemp("muse")
    state = muse_checkpoint(d / "model.pt", seed=7)
    muse_facts(d / "facts.json")
    return d / "model.pt", d / "facts.json", state


def test_expected_layout_is_exactly_the_upstream_key_list(checkpoint):
    path, facts, _ = checkpoint
    policy = import_muse(path, facts)
    spec = key_list("muse_hydra_coffee_keys")
    assert expected_shapes(policy) == {k: tuple(s) for k, s, _ in spec["state_dict"]}
    cfg = policy.cfg
    assert cfg.feature_order == ["ee_position", "ee_orientation", "gripper_pos",
                                 "image", "ego_image"]
    assert cfg.input_dim == 264 and cfg.num_keypoints == 64 and cfg.keypoint_feature_dim == 0
    assert [c.crop_offset for c in cfg.cameras] == [(12, 16), (12, 16)]
    assert cfg.shared_trunk and cfg.image_scale == 1.0 and cfg.post_lstm_dim == 1000
    assert (cfg.action_hidden, cfg.mode_hidden, cfg.sparse_hidden) == \
        ([1000, 1000], [1000, 1000], [1000, 1000, 1000])


def muse_forward(state, facts, obs):
    """muse's HYDRA eval step written directly from the state dict (center crop at (12, 16))."""
    trunk = nn.Sequential(*list(torchvision.models.resnet18().children())[:-2])
    trunk.load_state_dict({k: state["vision_encoder.net.net." + k] for k in trunk.state_dict()})
    trunk.eval()
    lstm = nn.LSTM(264, 1000, 2, batch_first=True)
    lstm.load_state_dict({k: state["action_decoder.decoder.recurrent_net." + k]
                          for k in lstm.state_dict()})

    def mlp(prefix, x, layers):
        for i in range(layers):
            x = F.linear(x, state[f"{prefix}.{2 * i}.weight"], state[f"{prefix}.{2 * i}.bias"])
            x = torch.relu(x) if i < layers - 1 else x
        return x

    pool = "vision_encoder.net.net.8."
    rows, hidden = [], None
    with torch.no_grad():
        for t in range(len(obs["image"])):
            if t % facts["flush_horizon"] == 0:
                hidden = None
            emb = []
            for cam in ("image", "ego_image"):
                x = torch.from_numpy(obs[cam][t]).float().permute(2, 0, 1)[None]  # raw 0..255
                f = trunk(x[:, :, 12:12 + 216, 16:16 + 288])
                att = torch.softmax(F.conv2d(f, state[pool + "nets.weight"],
                                             state[pool + "nets.bias"]).flatten(2)
                                    / state[pool + "temperature"], dim=-1)
                xy = torch.stack([(att * state[pool + "pos_x"]).sum(-1),
                                  (att * state[pool + "pos_y"]).sum(-1)], -1)
                emb.append(xy.flatten(1))
            x_t = torch.cat([torch.from_numpy(obs[k][t]).float()[None]
                             for k in ("ee_position", "ee_orientation", "gripper_pos")] + emb, -1)
            y, hidden = lstm(x_t[None], hidden)
            e = mlp("action_decoder.decoder.net", y[0], 1)
            wp = mlp("action_decoder.sparse_decoder.net", x_t, 4)[0]
            pos = wp[:3] * state["torch_stds.target/ee_position"] + \
                state["torch_means.target/ee_position"]
            quat = wp[3:] * state["torch_stds.target/ee_orientation"] + \
                state["torch_means.target/ee_orientation"]
            rows.append({"action": torch.tanh(mlp("action_decoder.action_head", e, 3))[0],
                         "mode_logits": mlp("action_decoder.mode_head", e, 3)[0],
                         "waypoint": torch.cat([pos, quat / (quat.norm() + 1e-8)])})
    return {k: torch.stack([r[k] for r in rows]).numpy() for k in rows[0]}


def test_import_reproduces_the_muse_eval_step(checkpoint):
    path, facts, state = checkpoint
    policy = import_muse(path, facts)
    inputs = random_inputs(policy.cfg, 12, seed=1)
    ours = record(policy, inputs)
    theirs = muse_forward(state, json.load(open(facts)), inputs)
    for k in theirs:
        np.testing.assert_allclose(ours[k], theirs[k], atol=1e-5, err_msg=k)
    assert np.ptp(ours["action"], axis=0).max() > 1e-3  # outputs depend on the inputs


@needs_hydra_rt
def test_imported_policy_runs_in_hydra_rt_within_1e4(checkpoint, tmp_path):
    """The user's path: import, reference over a recorded episode, check, run."""
    path, facts, _ = checkpoint
    rng = np.random.default_rng(2)
    episode = {f"obs/{cam}": rng.integers(0, 256, (12, 240, 320, 3), dtype=np.uint8)
               for cam in ("image", "ego_image")}
    episode.update({f"obs/{k}": rng.normal(size=(12, d)) * 0.3
                    for k, d in (("ee_position", 3), ("ee_orientation", 4), ("gripper_pos", 1))})
    np.savez(tmp_path / "episode.npz", **episode)
    blob, ref, errors, out = export_and_check(tmp_path, "--from", "muse", path, "--facts", facts,
                                              "--observations", tmp_path / "episode.npz")
    for k in ("action", "mode_logits", "waypoint"):
        assert errors[k] <= 1e-4, out
    assert "12/12 ticks agree" in out
    ours, torch_out = run_reference_episode(tmp_path, blob, ref)
    assert sorted(ours) == ["action", "mode_logits", "waypoint"]
    for k in ours:
        np.testing.assert_allclose(ours[k], torch_out[k], atol=1e-4, err_msg=k)
    np.testing.assert_array_equal(ours["mode_logits"].argmax(-1),
                                  torch_out["mode_logits"].argmax(-1))


def test_missing_unexpected_and_misshaped_keys_are_listed_together(checkpoint, tmp_path):
    path, facts, state = checkpoint
    bad = dict(state)
    del bad["action_decoder.sparse_decoder.net.2.bias"]
    bad["action_decoder.extra.weight"] = torch.zeros(2)
    bad["action_decoder.mode_head.4.weight"] = torch.zeros(3, 1000)
    torch.save({"step": 1, "model": bad}, tmp_path / "bad.pt")
    with pytest.raises(ValueError) as e:
        import_muse(tmp_path / "bad.pt", facts)
    msg = str(e.value)
    assert "missing key action_decoder.sparse_decoder.net.2.bias" in msg
    assert "unexpected key action_decoder.extra.weight" in msg
    assert "mis-shaped key action_decoder.mode_head.4.weight: [3, 1000], expected [2, 1000]" in msg


def test_crop_in_the_facts_is_checked_against_the_position_grid(checkpoint, tmp_path):
    path, _, _ = checkpoint
    muse_facts(tmp_path / "facts.json", crop=(160, 288))  # trunk output 5x9, grid holds 7x9
    with pytest.raises(ValueError, match=r"mis-shaped key vision_encoder.net.net.8.pos_x: "
                                         r"\[1, 63\], expected \[1, 45\]"):
        import_muse(path, tmp_path / "facts.json")


def test_facts_must_name_cameras_low_dim_and_flush_horizon(checkpoint, tmp_path):
    path, _, _ = checkpoint
    (tmp_path / "facts.json").write_text(json.dumps({"cameras": []}))
    with pytest.raises(ValueError, match=r"missing \['low_dim', 'flush_horizon'\]"):
        import_muse(path, tmp_path / "facts.json")


def test_decoder_input_order_from_the_facts_places_the_image_embedding(checkpoint, tmp_path):
    _, _, state = checkpoint
    facts = muse_facts(tmp_path / "facts.json")
    facts["decoder_input_order"] = ["img_embedding", "gripper_pos", "ee_position",
                                    "ee_orientation"]
    cfg = config_from_state(state, facts)
    assert cfg.feature_order == ["image", "ego_image", "gripper_pos", "ee_position",
                                 "ee_orientation"]
    facts["decoder_input_order"] = ["ee_position", "img_embedding"]
    with pytest.raises(ValueError, match="must list the low_dim names and img_embedding"):
        config_from_state(state, facts)
