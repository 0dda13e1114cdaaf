"""Synchronous cubic via-point paths for several arms (the paper's non-haptic GUI mode).

A new set-point starts, for every arm at once, a cubic path from the current desired pose
to the new one, ending at rest. From rest this is the paper's path: the straight line with
the time law ``s(tau) = 3 tau^2 - 2 tau^3`` (``tau = t / T``, zero velocity at both ends),
and the orientation on the geodesic ``R = exp(s phi) R_0`` with ``phi = log(R_1 R_0^T)``
(world frame).

A set-point that arrives while a path runs re-plans it as a cubic Hermite from the
current desired pose and velocity, so the reference stays continuous in pose and
velocity. The re-planned path keeps the running path's end time unless the change of
goal needs longer. That makes the path continuous in the set-point: the remainder of a
cubic is itself the cubic Hermite through its current state with the same end time, so
re-planning toward an unchanged goal gives the same path, and a goal moved by ``delta``
moves the reference by about as much (at most twice, tested; a longer duration, where the
limits need one, also goes to zero with ``delta``). An operator or a policy that streams set-points at
10 Hz, with exploration noise on them, therefore drives the arm along nearly the path of
its mean set-point. (Before 0.6.0 every changed set-point restarted the path with a
duration set by the remaining distance, so any noise changed the time law.)

The duration ``T`` is shared by all arms (synchronous via-points): the shortest, no
shorter than what remains of the running path, for which the re-planned path keeps
within the speed, acceleration and jerk limits of :class:`TrajectoryLimits` (a move from
rest: peak speed ``1.5 d / T``, peak acceleration ``6 d / T^2``, jerk ``12 d / T^3`` for a
distance ``d``). The remainder of a path that keeps within the limits does too, so an
unchanged goal keeps its end time; a goal moved by the operator in small steps (a delta
action, a streamed descent) gets the time the accumulated distance needs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.compiled import kernel
from controllers.kernel_call import KernelCall
from controllers.so3 import orientation_error_into, rotvec_to_matrix_into, skew_series_apply
from controllers.state import TaskReference

# Set-points closer than this (m, and rotation-matrix entries) count as unchanged: a
# decoded action that only differs from the goal by round-off leaves the path as it is.
SAME_SET_POINT = 1e-9
# The shortest path, s: one control tick. A numerical floor, not a limit; the
# acceleration and jerk limits set the duration of small moves.
SHORTEST_PATH = 1e-3
# Relative slack on the limits when re-planning: the remainder of a path that met them
# must meet them again despite round-off.
_LIMIT_SLACK = 1e-9
# Points per path at which the speed limit is checked (the velocity of a cubic Hermite is
# a quadratic in time; an even count includes the midpoint, the peak of a move from rest;
# between the points a re-planned path may exceed the limit by up to ~0.1 %).
_SPEED_SAMPLES = 32


@dataclass(frozen=True)
class TrajectoryLimits:
    """Speed, acceleration and jerk limits of via-point paths (tool frame origin, world frame).

    The speeds are the suite's operator-path defaults. The accelerations and jerks are far
    below the Panda's Cartesian limits (13 m/s^2, 6500 m/s^3, 25 rad/s^2 and
    12500 rad/s^3 in Franka's "Robot and interface specifications" for libfranka); they
    give small moves a smooth time law where the speed limit alone would make them
    abrupt: a move from rest of 2 mm takes 0.13 s, 1 cm 0.23 s, 5 cm 0.39 s, and from
    7.4 cm on the speed limit sets the time (0.6 s for 10 cm); a 0.1 rad turn takes 0.25 s.
    A train of small steps (10 Hz set-points moving 2 mm each) is followed as a smooth
    motion, not stop-and-go.

    Attributes:
        max_speed: peak tool speed, m/s.
        max_angular_speed: peak tool angular speed, rad/s.
        max_acceleration: peak tool acceleration, m/s^2.
        max_angular_acceleration: peak tool angular acceleration, rad/s^2.
        max_jerk: tool jerk (constant along a cubic), m/s^3.
        max_angular_jerk: tool angular jerk, rad/s^3.
    """

    max_speed: float = 0.25
    max_angular_speed: float = 1.0
    max_acceleration: float = 2.5
    max_angular_acceleration: float = 10.0
    max_jerk: float = 10.0
    max_angular_jerk: float = 100.0

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"TrajectoryLimits.{name} must be finite and > 0, got {value}")

    @property
    def packed(self) -> np.ndarray:
        """``[[speed, acceleration, jerk] linear, [...] angular]``, for the duration kernel."""
        return np.array(
            [
                [self.max_speed, self.max_acceleration, self.max_jerk],
                [self.max_angular_speed, self.max_angular_acceleration, self.max_angular_jerk],
            ]
        )


@kernel
def _within_limits(s: float, delta: np.ndarray, v0: np.ndarray, limit: np.ndarray) -> bool:
    """Whether the cubic Hermite from velocity ``v0`` (3,) over ``delta`` (3,), ending at rest
    after ``1 / s`` seconds, keeps within ``limit`` = [speed, acceleration, jerk]. A start
    speed above the limit is allowed (it cannot be undone at once) but not exceeded."""
    speed0 = np.sqrt(v0[0] * v0[0] + v0[1] * v0[1] + v0[2] * v0[2])
    max_speed = max(limit[0], speed0) * (1.0 + _LIMIT_SLACK)
    max_acc = limit[1] * (1.0 + _LIMIT_SLACK)
    max_jerk = limit[2] * (1.0 + _LIMIT_SLACK)
    jerk2 = 0.0
    acc0 = 0.0
    acc1 = 0.0
    for i in range(3):
        jerk = -12.0 * delta[i] * s * s * s + 6.0 * v0[i] * s * s
        a0 = 6.0 * delta[i] * s * s - 4.0 * v0[i] * s
        a1 = -6.0 * delta[i] * s * s + 2.0 * v0[i] * s
        jerk2 += jerk * jerk
        acc0 += a0 * a0
        acc1 += a1 * a1
    # The acceleration is linear in time: its peak is at an end.
    if jerk2 > max_jerk * max_jerk or acc0 > max_acc * max_acc or acc1 > max_acc * max_acc:
        return False
    for k in range(_SPEED_SAMPLES + 1):
        tau = k / _SPEED_SAMPLES
        a = 6.0 * tau * (1.0 - tau) * s
        b = (1.0 - tau) * (1.0 - 3.0 * tau)
        speed2 = 0.0
        for i in range(3):
            v = a * delta[i] + b * v0[i]
            speed2 += v * v
        if speed2 > max_speed * max_speed:
            return False
    return True


@kernel
def _all_within_limits(s: float, delta_pos: np.ndarray, delta_rotvec: np.ndarray, twist: np.ndarray, limits: np.ndarray) -> bool:
    for a in range(delta_pos.shape[0]):
        if not _within_limits(s, delta_pos[a], twist[a, :3], limits[0]):
            return False
        if not _within_limits(s, delta_rotvec[a], twist[a, 3:], limits[1]):
            return False
    return True


@kernel
def _shortest_duration(delta_pos: np.ndarray, delta_rotvec: np.ndarray, twist: np.ndarray, limits: np.ndarray, at_least: float) -> float:
    """The shortest duration >= ``at_least`` (s) for which every arm's cubic Hermite from its
    ``twist`` (n, 6) over ``delta_pos`` (n, 3) m and ``delta_rotvec`` (n, 3) rad keeps within
    ``limits`` (:attr:`TrajectoryLimits.packed`), to 1e-15 relative. Bisection on the
    inverse duration, between ``1 / at_least`` and 0 (an endless path keeps within any
    limit its start speed allows)."""
    s_high = 1.0 / at_least
    if _all_within_limits(s_high, delta_pos, delta_rotvec, twist, limits):
        return at_least
    s_low = 0.0
    for _ in range(60):
        s_mid = 0.5 * (s_low + s_high)
        if _all_within_limits(s_mid, delta_pos, delta_rotvec, twist, limits):
            s_low = s_mid
        else:
            s_high = s_mid
    return 1.0 / s_low if s_low > 0.0 else 1.0 / s_high


@kernel
def _left_jacobian_times(phi: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """out = J_l(phi) v: the angular velocity of exp(phi(t)) R_0 for dphi/dt = v."""
    theta = np.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
    if theta < 1e-9:
        a, b = 0.5, 1.0 / 6.0
    else:
        a = (1.0 - np.cos(theta)) / (theta * theta)
        b = (theta - np.sin(theta)) / (theta * theta * theta)
    skew_series_apply(phi, v, a, b, out)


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
        self._limits = self.limits.packed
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
        self._timing[:] = t, SHORTEST_PATH
        self.evaluate(t)

    def set_via_points(self, t: float, position: np.ndarray, rotation: np.ndarray) -> float:
        """Re-plan the synchronous paths at time ``t`` (s) toward new set-points
        (``(n_arms, 3)`` m and ``(n_arms, 3, 3)``, world frame).

        Paths start from the current desired pose and velocity and end at rest at the new
        set-points, no sooner than the running paths would have ended (see the module
        docstring). A set-point equal to the current goal (to round-off,
        ``SAME_SET_POINT``) leaves a running path undisturbed. Returns the remaining path
        duration (s).
        """
        position = np.asarray(position, dtype=np.float64)
        rotation = np.asarray(rotation, dtype=np.float64)
        if (
            np.max(np.abs(position - self.goal_position)) < SAME_SET_POINT
            and np.max(np.abs(rotation - self.goal_rotation)) < SAME_SET_POINT
        ):
            return self._remaining(t)
        self.evaluate(t)
        return self._start_paths(t, self.reference.position, self.reference.rotation, self.reference.twist, position, rotation)

    def hold_arm(self, t: float, arm: int, position: np.ndarray, rotation: np.ndarray) -> None:
        """From time ``t`` (s), ``arm`` holds the given pose (m, rotation matrix) at rest,
        and its set-point is that pose; the other arms go on along their paths unchanged.
        For a command source that hands an arm over to these paths: the arm's path
        starts where the other source left it."""
        self.evaluate(t)
        start_pos, start_rot, start_twist = self.reference.position.copy(), self.reference.rotation.copy(), self.reference.twist.copy()
        goal_pos, goal_rot = self.goal_position.copy(), self.goal_rotation.copy()
        start_pos[arm] = goal_pos[arm] = position
        start_rot[arm] = goal_rot[arm] = rotation
        start_twist[arm] = 0.0
        self._start_paths(t, start_pos, start_rot, start_twist, goal_pos, goal_rot)
        self.evaluate(t)

    def _remaining(self, t: float) -> float:
        """What remains of the running paths at time ``t`` (s), s."""
        return max(0.0, float(self._timing[0] + self._timing[1]) - t)

    def _start_paths(
        self, t: float, start_pos: np.ndarray, start_rot: np.ndarray, start_twist: np.ndarray, position: np.ndarray, rotation: np.ndarray
    ) -> float:
        """Cubic paths from the given start (pose, twist) to the given goals, from time
        ``t`` (s), of the shortest shared duration within the limits that is no shorter
        than what remains of the running paths; the duration (s)."""
        self._start_pos[:] = start_pos
        self._start_rot[:] = start_rot
        self._start_twist[:] = start_twist
        self._delta_pos[:] = position - self._start_pos
        for a in range(self.n_arms):  # log(R_goal R_start^T), without BLAS
            orientation_error_into(np.ascontiguousarray(rotation[a]), self._start_rot[a], self._delta_rotvec[a])
        self.goal_position[:] = position
        self.goal_rotation[:] = rotation
        at_least = max(SHORTEST_PATH, self._remaining(t))
        duration = _shortest_duration(self._delta_pos, self._delta_rotvec, self._start_twist, self._limits, at_least)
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
