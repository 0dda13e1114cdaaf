"""Synchronous cubic via-point paths for several arms (the paper's non-haptic GUI mode).

A new set-point starts, for every arm at once, a straight-line path from the current
desired pose to the new one with the cubic time law ``s(t) = 3 tau^2 - 2 tau^3``
(``tau = t / T``, zero velocity at both ends); the orientation follows the geodesic
(slerp) ``R(s) = exp(s phi) R_0`` with ``phi = log(R_1 R_0^T)`` in the world frame. The
duration ``T`` is shared by all arms (synchronous via-points) and chosen so that no arm
exceeds its speed limits (the cubic's peak speed is 1.5 d/T).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from controllers.so3 import matrix_to_rotvec_into, rotvec_to_matrix_into
from controllers.state import TaskReference


# Set-points closer than this (m, and rotation-matrix entries) count as unchanged: a
# decoded action that only differs from the goal by round-off must not restart the path.
SAME_SET_POINT = 1e-9


@dataclass(frozen=True)
class TrajectoryLimits:
    """Speed limits of via-point paths.

    Attributes:
        max_speed: peak tool speed, m/s.
        max_angular_speed: peak tool angular speed, rad/s.
        min_duration: shortest path, s (keeps tiny corrections smooth).
    """

    max_speed: float = 0.25
    max_angular_speed: float = 1.0
    min_duration: float = 0.2

    def __post_init__(self) -> None:
        for name in ("max_speed", "max_angular_speed", "min_duration"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"TrajectoryLimits.{name} must be finite and > 0, got {value}")


@numba.njit(cache=True)
def _evaluate_kernel(
    t: float,
    t0: float,
    duration: float,
    start_pos: np.ndarray,
    delta_pos: np.ndarray,
    start_rot: np.ndarray,
    delta_rotvec: np.ndarray,
    out_pos: np.ndarray,
    out_rot: np.ndarray,
    out_twist: np.ndarray,
) -> None:
    tau = (t - t0) / duration
    if tau <= 0.0:
        tau = 0.0
    elif tau >= 1.0:
        tau = 1.0
    s = tau * tau * (3.0 - 2.0 * tau)
    s_dot = 6.0 * tau * (1.0 - tau) / duration
    R = np.empty((3, 3))
    r = np.empty(3)
    for a in range(start_pos.shape[0]):
        for i in range(3):
            out_pos[a, i] = start_pos[a, i] + s * delta_pos[a, i]
            out_twist[a, i] = s_dot * delta_pos[a, i]
            out_twist[a, 3 + i] = s_dot * delta_rotvec[a, i]
            r[i] = s * delta_rotvec[a, i]
        rotvec_to_matrix_into(r, R)
        for i in range(3):
            for j in range(3):
                out_rot[a, i, j] = R[i, 0] * start_rot[a, 0, j] + R[i, 1] * start_rot[a, 1, j] + R[i, 2] * start_rot[a, 2, j]


class ViaPointTrajectory:
    """Cubic via-point paths for ``n_arms`` arms, evaluated into a :class:`TaskReference`."""

    def __init__(self, n_arms: int, limits: TrajectoryLimits | None = None) -> None:
        self.n_arms = n_arms
        self.limits = TrajectoryLimits() if limits is None else limits
        self.reference = TaskReference.zeros(n_arms)
        self.goal_position = np.zeros((n_arms, 3))
        self.goal_rotation = np.tile(np.eye(3), (n_arms, 1, 1))
        self._start_pos = np.zeros((n_arms, 3))
        self._delta_pos = np.zeros((n_arms, 3))
        self._start_rot = np.tile(np.eye(3), (n_arms, 1, 1))
        self._delta_rotvec = np.zeros((n_arms, 3))
        self._t0 = 0.0
        self._duration = 1.0

    def reset(self, t: float, position: np.ndarray, rotation: np.ndarray) -> None:
        """Hold the given poses (n_arms, 3) m and (n_arms, 3, 3) from time ``t`` (s)."""
        self.goal_position[:] = position
        self.goal_rotation[:] = rotation
        self._start_pos[:] = position
        self._start_rot[:] = rotation
        self._delta_pos[:] = 0.0
        self._delta_rotvec[:] = 0.0
        self._t0 = t
        self._duration = self.limits.min_duration
        self.evaluate(t)

    def set_via_points(self, t: float, position: np.ndarray, rotation: np.ndarray) -> float:
        """Start synchronous paths at time ``t`` (s) toward new set-points.

        Paths start from the current desired pose. A set-point equal to the current goal
        (to round-off, ``SAME_SET_POINT``) leaves a running path undisturbed. Returns the
        remaining path duration (s).
        """
        position = np.asarray(position, dtype=np.float64)
        rotation = np.asarray(rotation, dtype=np.float64)
        if np.max(np.abs(position - self.goal_position)) < SAME_SET_POINT and np.max(np.abs(rotation - self.goal_rotation)) < SAME_SET_POINT:
            return max(0.0, self._t0 + self._duration - t)
        self.evaluate(t)
        self._start_pos[:] = self.reference.position
        self._start_rot[:] = self.reference.rotation
        self._delta_pos[:] = position - self._start_pos
        rotvec = np.empty(3)
        for a in range(self.n_arms):
            matrix_to_rotvec_into(np.ascontiguousarray(rotation[a] @ self._start_rot[a].T), rotvec)
            self._delta_rotvec[a] = rotvec
        self.goal_position[:] = position
        self.goal_rotation[:] = rotation
        distance = float(np.max(np.linalg.norm(self._delta_pos, axis=1)))
        angle = float(np.max(np.linalg.norm(self._delta_rotvec, axis=1)))
        self._t0 = t
        self._duration = max(
            self.limits.min_duration,
            1.5 * distance / self.limits.max_speed,
            1.5 * angle / self.limits.max_angular_speed,
        )
        return self._duration

    def evaluate(self, t: float) -> TaskReference:
        """Desired poses and twists at time ``t`` (s), written into ``self.reference``."""
        ref = self.reference
        _evaluate_kernel(
            t,
            self._t0,
            self._duration,
            self._start_pos,
            self._delta_pos,
            self._start_rot,
            self._delta_rotvec,
            ref.position,
            ref.rotation,
            ref.twist,
        )
        return ref
