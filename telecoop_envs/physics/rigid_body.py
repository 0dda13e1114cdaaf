"""Small compiled helpers on rigid bodies for the tick models (world frame, SI).

MuJoCo's ``data.cvel`` holds each body's spatial velocity (angular, then linear) at the
centre of mass of its root's subtree; ``data.xfrc_applied`` takes a force and a torque at
the body's own centre of mass (``data.xipos``). These helpers move between those and a
point of the body.
"""

from __future__ import annotations

import numpy as np

from controllers.compiled import kernel


@kernel
def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@kernel
def dot(a: np.ndarray, b: np.ndarray) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def rotate_into(R: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """``out = R v`` for a 3x3 rotation (numba's ``@`` would need a BLAS); ``out`` may not
    alias ``v``."""
    out[0] = R[0, 0] * v[0] + R[0, 1] * v[1] + R[0, 2] * v[2]
    out[1] = R[1, 0] * v[0] + R[1, 1] * v[1] + R[1, 2] * v[2]
    out[2] = R[2, 0] * v[0] + R[2, 1] * v[1] + R[2, 2] * v[2]


@kernel
def rotate_back_into(R: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """``out = R^T v``; ``out`` may not alias ``v``."""
    out[0] = R[0, 0] * v[0] + R[1, 0] * v[1] + R[2, 0] * v[2]
    out[1] = R[0, 1] * v[0] + R[1, 1] * v[1] + R[2, 1] * v[2]
    out[2] = R[0, 2] * v[0] + R[1, 2] * v[1] + R[2, 2] * v[2]


@kernel
def point_velocity_into(cvel: np.ndarray, subtree_com: np.ndarray, body: int, root: int, point: np.ndarray, out: np.ndarray) -> None:
    """World velocity (m/s) of a point fixed to ``body`` into ``out`` (cvel is given at the
    root's subtree CoM). Written out per component: these helpers run several times per
    tick, and numpy-style temporaries each cost a heap allocation."""
    w = cvel[body]
    rx, ry, rz = point[0] - subtree_com[root, 0], point[1] - subtree_com[root, 1], point[2] - subtree_com[root, 2]
    out[0] = w[3] + (w[1] * rz - w[2] * ry)
    out[1] = w[4] + (w[2] * rx - w[0] * rz)
    out[2] = w[5] + (w[0] * ry - w[1] * rx)


@kernel
def add_scaled_force_at_point(xfrc: np.ndarray, xipos: np.ndarray, body: int, force: np.ndarray, point: np.ndarray, scale: float) -> None:
    """Add ``scale`` times a world force (N) acting at world ``point`` on ``body`` to
    ``xfrc_applied`` (the force and its moment about the body's centre of mass)."""
    fx, fy, fz = scale * force[0], scale * force[1], scale * force[2]
    rx, ry, rz = point[0] - xipos[body, 0], point[1] - xipos[body, 1], point[2] - xipos[body, 2]
    xfrc[body, 0] += fx
    xfrc[body, 1] += fy
    xfrc[body, 2] += fz
    xfrc[body, 3] += ry * fz - rz * fy
    xfrc[body, 4] += rz * fx - rx * fz
    xfrc[body, 5] += rx * fy - ry * fx


@kernel
def add_force_at_point(xfrc: np.ndarray, xipos: np.ndarray, body: int, force: np.ndarray, point: np.ndarray) -> None:
    """Add a world force (N) acting at world ``point`` on ``body`` to ``xfrc_applied``."""
    add_scaled_force_at_point(xfrc, xipos, body, force, point, 1.0)
