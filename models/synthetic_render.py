"""A tiny top-down renderer for the synthetic peg task (uint8 HxWx3, RGB).

The camera looks straight down on x in [0.2, 0.8] m (rows), y in [-0.3, 0.3] m
(columns) for a square image; a wider image sees more of y at the same
pixel size. The hole is a dark square, the peg a red square (drawn larger when
lifted), the gripper a blue ring whose radius grows with height, with two
finger dots along its yaw that close with the gripper.
"""
import numpy as np

X0, Y0, SPAN = 0.2, -0.3, 0.6
TABLE = (200, 190, 170)


def pixel_grid(size):
    """size: pixels (square) or (height, width)."""
    h, w = (size, size) if np.isscalar(size) else size
    rows = (np.arange(h) + 0.5) / h * SPAN
    cols = (np.arange(w) + 0.5 - (w - h) / 2) / h * SPAN
    return np.meshgrid(X0 + rows, Y0 + cols, indexing="ij")  # (x of each row, y of each column)


def in_square(gx, gy, center, yaw, half):
    dx, dy = gx - center[0], gy - center[1]
    c, s = np.cos(yaw), np.sin(yaw)
    return (np.abs(c * dx + s * dy) < half) & (np.abs(-s * dx + c * dy) < half)


def render_scene(pos, yaw, grip, peg, peg_yaw, hole, hole_yaw, size):
    gx, gy = pixel_grid(size)
    img = np.empty(gx.shape + (3,), np.uint8)
    img[:] = TABLE
    img[in_square(gx, gy, hole, hole_yaw, 0.025)] = (40, 40, 40)
    img[in_square(gx, gy, peg, peg_yaw, 0.018 + 0.05 * peg[2])] = (200, 30, 30)
    r = np.hypot(gx - pos[0], gy - pos[1])
    radius = 0.02 + 0.1 * pos[2]
    img[np.abs(r - radius) < 0.006] = (30, 60, 200)
    spread = 0.03 * (1.0 - grip) + 0.008
    for sign in (-1, 1):
        fx = pos[0] - sign * spread * np.sin(yaw)
        fy = pos[1] + sign * spread * np.cos(yaw)
        img[np.hypot(gx - fx, gy - fy) < 0.008] = (240, 240, 60)
    return img
