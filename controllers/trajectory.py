"""Synchronous cubic via-point paths for several arms (the paper's non-haptic GUI mode).

A new set-point starts, for every arm at once, a cubic path from the current desired pose
to the new one, ending at rest. From rest this is the paper's path: the straight line with
the time law ``s(tau) = 3 tau^2 - 2 tau^3`` (``tau = t / T``, zero velocity at both ends),
and the orientation on the geodesic ``R = exp(s phi) R_0`` with ``phi = log(R_1 R_0^T)``
(world frame). When a new set-point interrupts a running path, the new cubic starts with
the current desired velocity instead of zero (cubic Hermite), so streamed set-points
(an operator or a policy at 10 Hz) keep the arm moving rather than restarting it from
rest at every step; the reference stays continuous in pose and velocity.

The duration ``T`` is shared by all arms (synchronous via-points) and chosen so that a
path from rest stays within the speed limits (the cubic's peak speed is 1.5 d/T).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.compiled import kernel
from controllers.kernel_call import KernelCall
from controllers.so3 import matrix_to_rotvec_into, rotvec_to_matrix_into
from controllers.state import TaskReference

# Set-points closer than this (m, and rotation-matrix entries) count as unchanged: a
# decoded action that only differs from the goal by round-off must not restart the path.
SAME_SET_POINT = 1e-9


@dataclass(frozen=True)
class TrajectoryLimits:
    """Speed limits of via-point paths.

    Attributes:
        max_speed: peak tool speed of a path from rest, m/s.
        max_angular_speed: peak tool angular speed of a path from rest, rad/s.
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


@kernel
def _left_jacobian_times(phi: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = J_l(phi) v: the angular velocity of exp(phi(t)) R_0 for dphi/dt = v."""
    theta = np.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
    if theta < 1e-9:
        a, b = 0.5, 1.0 / 6.0
    else:
        a = (1.0 - np.cos(theta)) / (theta * theta)
        b = (theta - np.sin(theta)) / (theta * theta * theta)
    c0 = phi[1] * v[2] - phi[2] * v[1]
    c1 = phi[2] * v[0] - phi[0] * v[2]
    c2 = phi[0] * v[1] - phi[1] * v[0]
    cc0 = phi[1] * c2 - phi[2] * c1
    cc1 = phi[2] * c0 - phi[0] * c2
    cc2 = phi[0] * c1 - phi[1] * c0
    out[0] = v[0] + a * c0 + b * cc0
    out[1] = v[1] + a * c1 + b * cc1
    out[2] = v[2] + a * c2 + b * cc2


@kernel
def _evaluate_kernel(
    t: float,
    t0: float,
    duration: float,
    start_pos: np.ndarray,
    delta_pos: np.ndarray,
    start_twist: np.ndarray,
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
    # Cubic Hermite ending at rest: p = p0 + h01 delta + h10 T v0.
    h01 = tau * tau * (3.0 - 2.0 * tau)
    h10 = tau * (1.0 - tau) * (1.0 - tau)
    dh01 = 6.0 * tau * (1.0 - tau) / duration
    dh10 = (1.0 - tau) * (1.0 - 3.0 * tau) / duration
    R = np.empty((3, 3))
    phi = np.empty(3)
    phi_dot = np.empty(3)
    omega = np.empty(3)
    for a in range(start_pos.shape[0]):
        for i in range(3):
            out_pos[a, i] = start_pos[a, i] + h01 * delta_pos[a, i] + h10 * duration * start_twist[a, i]
            out_twist[a, i] = dh01 * delta_pos[a, i] + dh10 * duration * start_twist[a, i]
            phi[i] = h01 * delta_rotvec[a, i] + h10 * duration * start_twist[a, 3 + i]
            phi_dot[i] = dh01 * delta_rotvec[a, i] + dh10 * duration * start_twist[a, 3 + i]
        _left_jacobian_times(phi, phi_dot, omega)
        rotvec_to_matrix_into(phi, R)
        for i in range(3):
            out_twist[a, 3 + i] = omega[i]
            for j in range(3):
                out_rot[a, i, j] = R[i, 0] * start_rot[a, 0, j] + R[i, 1] * start_rot[a, 1, j] + R[i, 2] * start_rot[a, 2, j]


@kernel
def _evaluate_at_clock(
    clock: np.ndarray, timing: np.ndarray, start_pos: np.ndarray, delta_pos: np.ndarray, start_twist: np.ndarray,
    start_rot: np.ndarray, delta_rotvec: np.ndarray, out_pos: np.ndarray, out_rot: np.ndarray, out_twist: np.ndarray,
) -> None:  # fmt: skip
    """:func:`_evaluate_kernel` at the time ``clock[0]``, the paths' start and duration in ``timing``."""
    _evaluate_kernel(
        clock[0], timing[0], timing[1], start_pos, delta_pos, start_twist, start_rot, delta_rotvec, out_pos, out_rot, out_twist
    )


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
        self._start_twist = np.zeros((n_arms, 6))
        self._start_rot = np.tile(np.eye(3), (n_arms, 1, 1))
        self._delta_rotvec = np.zeros((n_arms, 3))
        self._timing = np.array([0.0, 1.0])  # the paths' start time and duration, s (an array: kernel calls read it live)

    def reset(self, t: float, position: np.ndarray, rotation: np.ndarray) -> None:
        """Hold the given poses (n_arms, 3) m and (n_arms, 3, 3) at rest from time ``t`` (s)."""
        self.goal_position[:] = position
        self.goal_rotation[:] = rotation
        self._start_pos[:] = position
        self._start_rot[:] = rotation
        self._delta_pos[:] = 0.0
        self._delta_rotvec[:] = 0.0
        self._start_twist[:] = 0.0
        self._timing[:] = t, self.limits.min_duration
        self.evaluate(t)

    def set_via_points(self, t: float, position: np.ndarray, rotation: np.ndarray) -> float:
        """Start synchronous paths at time ``t`` (s) toward new set-points.

        Paths start from the current desired pose and velocity. A set-point equal to the
        current goal (to round-off, ``SAME_SET_POINT``) leaves a running path undisturbed.
        Returns the remaining path duration (s).
        """
        position = np.asarray(position, dtype=np.float64)
        rotation = np.asarray(rotation, dtype=np.float64)
        if (
            np.max(np.abs(position - self.goal_position)) < SAME_SET_POINT
            and np.max(np.abs(rotation - self.goal_rotation)) < SAME_SET_POINT
        ):
            return max(0.0, self._timing[0] + self._timing[1] - t)
        self.evaluate(t)
        return self._start_paths(t, self.reference.position, self.reference.rotation, self.reference.twist, position, rotation)

    def hold_arm(self, t: float, arm: int, position: np.ndarray, rotation: np.ndarray) -> None:
        """From time ``t`` (s), ``arm`` holds the given pose (m, rotation matrix) at rest,
        and its set-point is that pose; the other arms go on along their paths (restarted
        from their current desired pose and velocity toward their goals). For a command
        source that hands an arm over to these paths: the arm's path starts where the
        other source left it."""
        self.evaluate(t)
        start_pos, start_rot, start_twist = self.reference.position.copy(), self.reference.rotation.copy(), self.reference.twist.copy()
        goal_pos, goal_rot = self.goal_position.copy(), self.goal_rotation.copy()
        start_pos[arm] = goal_pos[arm] = position
        start_rot[arm] = goal_rot[arm] = rotation
        start_twist[arm] = 0.0
        self._start_paths(t, start_pos, start_rot, start_twist, goal_pos, goal_rot)
        self.evaluate(t)

    def _start_paths(
        self, t: float, start_pos: np.ndarray, start_rot: np.ndarray, start_twist: np.ndarray, position: np.ndarray, rotation: np.ndarray
    ) -> float:
        """Cubic paths of a shared duration from the given start (pose, twist) to the given
        goals, from time ``t``; the duration (s)."""
        self._start_pos[:] = start_pos
        self._start_rot[:] = start_rot
        self._start_twist[:] = start_twist
        self._delta_pos[:] = position - self._start_pos
        rotvec = np.empty(3)
        for a in range(self.n_arms):
            matrix_to_rotvec_into(np.ascontiguousarray(rotation[a] @ self._start_rot[a].T), rotvec)
            self._delta_rotvec[a] = rotvec
        self.goal_position[:] = position
        self.goal_rotation[:] = rotation
        distance = float(np.max(np.linalg.norm(self._delta_pos, axis=1)))
        angle = float(np.max(np.linalg.norm(self._delta_rotvec, axis=1)))
        duration = max(self.limits.min_duration, 1.5 * distance / self.limits.max_speed, 1.5 * angle / self.limits.max_angular_speed)
        self._timing[:] = t, duration
        return duration

    def evaluate(self, t: float) -> TaskReference:
        """Desired poses and twists at time ``t`` (s), written into ``self.reference``."""
        ref = self.reference
        timing = self._timing
        _evaluate_kernel(t, timing[0], timing[1], *self._path_arrays())
        return ref

    def evaluate_call(self, clock: np.ndarray) -> KernelCall:
        """The kernel call of :meth:`evaluate` at the time ``clock[0]`` (s) as it is when
        the call runs (the paths as they are then, too)."""
        return KernelCall(_evaluate_at_clock, (clock, self._timing, *self._path_arrays()))

    def _path_arrays(self) -> tuple[np.ndarray, ...]:
        ref = self.reference
        return (
            self._start_pos,
            self._delta_pos,
            self._start_twist,
            self._start_rot,
            self._delta_rotvec,
            ref.position,
            ref.rotation,
            ref.twist,
        )
