"""Python twin of the C++ WaypointController (include/hydra/waypoint_controller.h).

The HYDRA authors' linear waypoint controller T (muse ``wp_dyn``), used for
action relabeling. Per tick, from the current pose toward the target:

    dpos    = clip_norm(target_pos - pos, max_pos_step)
    angle   = rotation angle between the quaternions, in [0, pi] (sign-invariant)
    goal    = slerp(quat, target_quat, min(angle, max_rot_step) / angle), shortest path
    drot    = roll-pitch-yaw of goal * quat^-1 (a world-frame delta)
    dpos, drot each scaled down uniformly so max|component| <= the step limit
    reached = |target_pos - pos| < pos_tolerance and angle < rot_tolerance

Quaternions are xyzw. The arithmetic mirrors runtime/control/quaternion.cc and
waypoint_controller.cc operation for operation; tests hold the two to 1e-9.
Inputs may carry any leading batch shape (broadcast against each other).
"""
from dataclasses import dataclass

import numpy as np

UNIT_QUAT_TOLERANCE = 1e-3  # kUnitQuatTolerance in include/hydra/pose.h


@dataclass(frozen=True)
class WaypointControllerParams:
    max_pos_step: float = 0.025   # m per tick
    max_rot_step: float = 0.25    # rad per tick
    pos_tolerance: float = 0.0075  # m
    rot_tolerance: float = 0.075   # rad
    normalized_output: bool = False
    pos_scale: float = 0.05  # m per unit of normalized output
    rot_scale: float = 0.5   # rad per unit of normalized output

    @staticmethod
    def real_robot():
        """Polymetis at 10 Hz (muse fast_dynamics): 0.025 m, 0.25 rad, metric."""
        return WaypointControllerParams()

    @staticmethod
    def sim():
        """robosuite at 20 Hz: 0.05 m, 0.5 rad, normalized by 0.05 m and 0.5 rad."""
        return WaypointControllerParams(max_pos_step=0.05, max_rot_step=0.5,
                                        normalized_output=True, pos_scale=0.05, rot_scale=0.5)

    def validate(self):
        for name in ("max_pos_step", "max_rot_step", "pos_tolerance", "rot_tolerance",
                     "pos_scale", "rot_scale"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"waypoint controller: {name} must be finite and > 0, got {v}")


def _dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2] + a[..., 3] * b[..., 3]


def _normalized(q):
    return q / np.sqrt(_dot(q, q))[..., None]


def _conjugate(q):
    return np.stack([-q[..., 0], -q[..., 1], -q[..., 2], q[..., 3]], axis=-1)


def _multiply(a, b):
    """Hamilton product a * b, xyzw."""
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def _angle_between(a, b):
    r = _multiply(_conjugate(a), b)
    v = np.sqrt(r[..., 0] * r[..., 0] + r[..., 1] * r[..., 1] + r[..., 2] * r[..., 2])
    return 2.0 * np.arctan2(v, np.abs(r[..., 3]))


def _slerp(a, b, t):
    """Shortest-path slerp of unit quaternions."""
    sign = np.where(_dot(a, b) < 0.0, -1.0, 1.0)[..., None]
    bb = sign * b
    half = 0.5 * _angle_between(a, bb)
    same = half == 0.0
    s = np.where(same, 1.0, np.sin(half))
    ka = np.where(same, 1.0, np.sin((1.0 - t) * half) / s)[..., None]
    kb = np.where(same, 0.0, np.sin(t * half) / s)[..., None]
    return np.where(same[..., None], a, _normalized(ka * a + kb * bb))


def _to_rpy(q):
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=-1)


def _clip_max_abs(v, limit):
    m = np.max(np.abs(v), axis=-1)
    with np.errstate(divide="ignore"):
        k = np.where(m > limit, limit / m, 1.0)
    return v * k[..., None]


def _validate(pos, quat, what):
    if not np.all(np.isfinite(pos)):
        raise ValueError(f"{what}: position is not finite")
    if not np.all(np.isfinite(quat)):
        raise ValueError(f"{what}: quaternion is not finite")
    norm = np.sqrt(_dot(quat, quat))
    if not np.all(np.abs(norm - 1.0) <= UNIT_QUAT_TOLERANCE):
        raise ValueError(f"{what}: quaternion xyzw is not unit (norm {norm})")


class WaypointController:
    def __init__(self, params=None):
        self.params = params if params is not None else WaypointControllerParams.real_robot()
        self.params.validate()

    def step(self, pos, quat_xyzw, target_pos, target_quat_xyzw):
        """One tick -> (action [..., 6] = [dpos, drot rpy], reached [...] bool).

        Raises ValueError on a non-finite input or a non-unit quaternion."""
        p = self.params
        arrays = [np.asarray(a, dtype=np.float64) for a in (pos, quat_xyzw, target_pos,
                                                           target_quat_xyzw)]
        for a, n in zip(arrays, (3, 4, 3, 4)):
            if a.ndim == 0 or a.shape[-1] != n:
                raise ValueError(f"expected positions [..., 3] and quaternions [..., 4], "
                                 f"got shapes {[b.shape for b in arrays]}")
        lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
        cp, cq, tp, tq = (np.broadcast_to(a, lead + a.shape[-1:]) for a in arrays)
        _validate(cp, cq, "current")
        _validate(tp, tq, "target")
        cq, tq = _normalized(cq), _normalized(tq)

        d = tp - cp
        dist = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
        with np.errstate(divide="ignore", invalid="ignore"):
            pos_k = np.where(dist > p.max_pos_step, p.max_pos_step / dist, 1.0)
        dpos = d * pos_k[..., None]

        angle = _angle_between(cq, tq)
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.where(angle > p.max_rot_step, p.max_rot_step / angle, 1.0)
        goal = _slerp(cq, tq, frac)
        drot = _to_rpy(_multiply(goal, _conjugate(cq)))

        dpos = _clip_max_abs(dpos, p.max_pos_step)
        drot = _clip_max_abs(drot, p.max_rot_step)
        reached = (dist < p.pos_tolerance) & (angle < p.rot_tolerance)
        if p.normalized_output:
            dpos = dpos / p.pos_scale
            drot = drot / p.rot_scale
        action = np.concatenate([dpos, drot], axis=-1)
        return action, (bool(reached) if reached.ndim == 0 else reached)
