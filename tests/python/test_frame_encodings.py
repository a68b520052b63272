"""Camera frames as (frame, encoding) pairs in the binding: every colour
encoding equals the bare configured-order frame bitwise (which test_binding.py
holds to PyTorch); mono8 is refused by name; InputSpec reports encoding and crop."""
import numpy as np
import pytest

from exporter.reference import random_inputs
from hydra_binding import export_fixture, hydra_rt



@pytest.fixture(scope="module")
def policy_and_inputs(tmp_path_factory):
    cfg, blob = export_fixture(tmp_path_factory.mktemp("enc"), "small_two_camera")
    inputs = {k: v[0] for k, v in random_inputs(cfg, 1, seed=4).items()}
    return hydra_rt.Policy(blob), inputs


def encode(frame, frame_order, encoding):
    """`frame` (in `frame_order`, 'rgb8' or 'bgr8') laid out as `encoding`."""
    rgb = frame if frame_order == "rgb8" else frame[..., ::-1]
    out = rgb[..., ::-1] if encoding.startswith("bgr") else rgb
    if encoding.endswith("a8"):
        out = np.concatenate([out, np.full(out.shape[:2] + (1,), 7, np.uint8)], axis=-1)
    return np.ascontiguousarray(out)


def test_input_specs_report_encoding_and_crop(policy_and_inputs):
    policy, _ = policy_and_inputs
    assert [(s.name, s.encoding, s.crop) for s in policy.inputs[:3]] == [
        ("image", "rgb8", (40, 56)), ("ego_image", "bgr8", (40, 56)), ("ee_position", "", (0, 0))]


@pytest.mark.parametrize("encoding", ["rgb8", "bgr8", "rgba8", "bgra8"])
def test_every_colour_encoding_equals_the_configured_frame(policy_and_inputs, encoding):
    policy, inputs = policy_and_inputs
    policy.reset()
    want = policy.step(inputs).as_dict()
    order = {s.name: s.encoding for s in policy.inputs}
    encoded = {k: (encode(v, order[k], encoding), encoding) if order[k] else v
               for k, v in inputs.items()}
    policy.reset()
    got = policy.step(encoded).as_dict()
    for k in want:
        assert got[k].tobytes() == want[k].tobytes(), k


def test_mono8_and_unknown_encodings_are_refused(policy_and_inputs):
    policy, inputs = policy_and_inputs
    mono = np.zeros((48, 64), np.uint8)
    with pytest.raises(ValueError, match="camera 'image': mono8 frames cannot feed this model, "
                                         "which reads BGR"):
        policy.step({**inputs, "image": (mono, "mono8")})
    with pytest.raises(ValueError, match="unknown pixel encoding 'yuv422'"):
        policy.step({**inputs, "image": (inputs["image"], "yuv422")})
    with pytest.raises(ValueError, match=r"expected shape \(height, width, 4\), got \(48, 64, 3\)"):
        policy.step({**inputs, "image": (inputs["image"], "rgba8")})
