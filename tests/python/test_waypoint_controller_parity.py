"""The Python twin and the C++ WaypointController agree to 1e-9 on 1,000 seeded cases.

Runs build/tests/cpp/control/waypoint_controller_cases (HYDRA_BUILD_DIR overrides
build/); skipped only when that executable has not been built.
"""
import os
import subprocess

import numpy as np
import pytest

from models.waypoint_controller import WaypointController, WaypointControllerParams

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("HYDRA_BUILD_DIR", os.path.join(REPO, "build"))
CASES_EXE = os.path.join(BUILD, "tests", "cpp", "control", "waypoint_controller_cases")
# A cross build's emulator command (e.g. "qemu-aarch64 -L <sysroot>"), set by ctest.
EMULATOR = os.environ.get("HYDRA_EMULATOR", "").split()

pytestmark = pytest.mark.skipif(
    not os.access(CASES_EXE, os.X_OK),
    reason=f"{CASES_EXE} is not built (build the waypoint_controller_cases target "
           f"or set HYDRA_BUILD_DIR)")

PRESETS = [WaypointControllerParams.real_robot(), WaypointControllerParams.sim()]


def _random_quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _axis_angle_quat(axis, angle):
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    return np.concatenate([axis * np.sin(angle / 2), [np.cos(angle / 2)]])


def _mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz])


def _case(rng, kind):
    params = PRESETS[rng.integers(2)]
    if rng.random() < 0.2:  # random limits and tolerances too
        params = WaypointControllerParams(
            max_pos_step=10 ** rng.uniform(-3, 0), max_rot_step=10 ** rng.uniform(-2, 0.5),
            pos_tolerance=10 ** rng.uniform(-4, -1), rot_tolerance=10 ** rng.uniform(-3, -0.5),
            normalized_output=bool(rng.integers(2)), pos_scale=10 ** rng.uniform(-2, 0),
            rot_scale=10 ** rng.uniform(-1, 0.5))
    pos = rng.uniform(-1, 1, 3)
    quat = _random_quat(rng)
    offset = rng.normal(size=3) * 10 ** rng.uniform(-5, 0.3)
    if kind == "random":
        tquat = _random_quat(rng)
    elif kind == "sign_flip":
        tquat = -_mul(quat, _axis_angle_quat(rng.normal(size=3), rng.uniform(0, 1.0)))
        if rng.random() < 0.3:
            tquat = -quat
    elif kind == "half_turn":
        axis = rng.normal(size=3) if rng.random() < 0.7 else np.eye(3)[rng.integers(3)]
        tquat = _mul(quat, _axis_angle_quat(axis, np.pi)) * rng.choice([-1.0, 1.0])
        if rng.random() < 0.3:
            quat = np.array([0.0, 0.0, 0.0, 1.0])
            tquat = np.concatenate([np.eye(3)[rng.integers(3)], [0.0]])
    elif kind == "zero_error":
        tquat = quat.copy() if rng.random() < 0.7 else -quat
        offset = np.zeros(3)
    elif kind == "tiny_angle":
        tquat = _mul(quat, _axis_angle_quat(rng.normal(size=3), 10 ** rng.uniform(-12, -3)))
        offset = offset * 1e-4
    else:  # "near_step": angle just around the per-tick rotation cap
        angle = params.max_rot_step * (1 + rng.normal() * 1e-3)
        tquat = _mul(quat, _axis_angle_quat(rng.normal(size=3), min(angle, np.pi)))
    if rng.random() < 0.2:  # off-unit within tolerance: both renormalize
        quat = quat * (1 + rng.uniform(-5e-4, 5e-4))
        tquat = tquat * (1 + rng.uniform(-5e-4, 5e-4))
    return params, pos, quat, pos + offset, tquat


KINDS = ["random", "sign_flip", "half_turn", "zero_error", "tiny_angle", "near_step"]


def _line(params, *arrays):
    fields = [params.max_pos_step, params.max_rot_step, params.pos_tolerance,
              params.rot_tolerance, 1.0 if params.normalized_output else 0.0,
              params.pos_scale, params.rot_scale]
    fields += [float(v) for a in arrays for v in a]
    return " ".join(repr(float(f)) for f in fields)


def _run_cpp(lines):
    out = subprocess.run([*EMULATOR, CASES_EXE], input="\n".join(lines) + "\n",
                         capture_output=True, text=True, check=True,
                         timeout=120).stdout.splitlines()
    assert len(out) == len(lines)
    return out


def test_twin_matches_cpp_on_1000_seeded_cases():
    rng = np.random.default_rng(20231107)
    cases = [_case(rng, KINDS[i % len(KINDS)]) for i in range(1000)]
    results = _run_cpp([_line(*c) for c in cases])
    worst = 0.0
    for i, (case, result) in enumerate(zip(cases, results)):
        fields = result.split()
        assert fields[0] == "ok", f"case {i} ({KINDS[i % len(KINDS)]}): C++ said {result}"
        cpp_action = np.array([float(f) for f in fields[1:7]])
        cpp_reached = fields[7] == "1"
        params, pos, quat, tpos, tquat = case
        action, reached = WaypointController(params).step(pos, quat, tpos, tquat)
        err = np.max(np.abs(action - cpp_action))
        worst = max(worst, err)
        assert err <= 1e-9, f"case {i} ({KINDS[i % len(KINDS)]}): {action} vs {cpp_action}"
        assert reached == cpp_reached, f"case {i} ({KINDS[i % len(KINDS)]}): reached differs"
    assert worst <= 1e-9


def test_twin_and_cpp_reject_the_same_bad_inputs():
    params = WaypointControllerParams.real_robot()
    good_pos, good_quat = np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])
    bad = [
        (np.array([np.nan, 0, 0]), good_quat, good_pos, good_quat),
        (good_pos, good_quat, np.array([0, np.inf, 0]), good_quat),
        (good_pos, np.array([0.0, 0.0, 0.0, 1.01]), good_pos, good_quat),
        (good_pos, good_quat, good_pos, np.array([0.0, 0.0, 0.0, 0.0])),
        (good_pos, good_quat, good_pos, np.array([np.nan, 0.0, 0.0, 1.0])),
    ]
    results = _run_cpp([_line(params, *b) for b in bad])
    for b, result in zip(bad, results):
        assert result.startswith("error "), result
        with pytest.raises(ValueError):
            WaypointController(params).step(*b)
