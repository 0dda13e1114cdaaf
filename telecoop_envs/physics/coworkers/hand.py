"""A person's hand holding a body: a 6-DoF spring-damper toward where the hand wants it.

The hand's translational endpoint impedance during a maintained posture is a few hundred
N/m of stiffness and 5-20 N s/m of damping (Tsuji et al. 1995, "Human hand impedance
characteristics during maintained posture", Biol. Cybern. 72), the same source as the
haptic operator's hand (:class:`telecoop_envs.teleop.HumanHandParams`). The rotational
values are an estimate: 5 N m/rad lets a 0.6 kg tool held 0.1 m off the wrist sag about
7 deg under its weight, what a relaxed grip allows, and 0.1 N m s/rad damps it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.compiled import kernel
from controllers.so3 import orientation_error_into
from controllers.validation import require_positive


@dataclass(frozen=True)
class HandImpedance:
    """Endpoint impedance of a person's hand on a held body (SI).

    Attributes:
        stiffness: translational stiffness, N/m.
        damping: translational damping, N s/m.
        rotational_stiffness: N m/rad.
        rotational_damping: N m s/rad.
    """

    stiffness: float = 400.0
    damping: float = 10.0
    rotational_stiffness: float = 5.0
    rotational_damping: float = 0.1

    def __post_init__(self) -> None:
        require_positive(self, ("stiffness", "damping", "rotational_stiffness", "rotational_damping"))

    def packed(self) -> np.ndarray:
        """(stiffness, damping, rotational stiffness, rotational damping)."""
        return np.array([self.stiffness, self.damping, self.rotational_stiffness, self.rotational_damping])


@kernel
def hand_wrench_into(
    impedance: np.ndarray,
    target: np.ndarray,
    target_rotation: np.ndarray,
    position: np.ndarray,
    rotation: np.ndarray,
    velocity: np.ndarray,
    angular_velocity: np.ndarray,
    free_axis: np.ndarray,
    force: np.ndarray,
    torque: np.ndarray,
    angle: np.ndarray,
) -> None:
    """Force (N) and torque (N m), world frame, of the hand on the held point, into
    ``force`` and ``torque`` (``angle``: a scratch 3-vector). Allocates nothing.

    The spring pulls ``position`` toward ``target`` and ``rotation`` toward
    ``target_rotation``; the dampers resist the point's ``velocity`` and the body's
    ``angular_velocity``. Along the unit ``free_axis`` (zero vector: none) the spring is
    left out, so a force the caller adds along it is what the hand pushes with (force
    control along the tool's axis, as a person pushing a drill does).
    """
    e0, e1, e2 = target[0] - position[0], target[1] - position[1], target[2] - position[2]
    along = e0 * free_axis[0] + e1 * free_axis[1] + e2 * free_axis[2]
    force[0] = impedance[0] * (e0 - along * free_axis[0]) - impedance[1] * velocity[0]
    force[1] = impedance[0] * (e1 - along * free_axis[1]) - impedance[1] * velocity[1]
    force[2] = impedance[0] * (e2 - along * free_axis[2]) - impedance[1] * velocity[2]
    orientation_error_into(target_rotation, rotation, angle)
    for k in range(3):
        torque[k] = impedance[2] * angle[k] - impedance[3] * angular_velocity[k]


@kernel
def minimum_jerk_into(start: np.ndarray, goal: np.ndarray, t: float, duration: float, out: np.ndarray) -> None:
    """Flash and Hogan's (1985) minimum-jerk point-to-point profile at time ``t`` (s),
    into ``out`` (which may not alias ``start`` or ``goal``)."""
    s = min(max(t / duration, 0.0), 1.0)
    blend = 10.0 * s**3 - 15.0 * s**4 + 6.0 * s**5
    for k in range(3):
        out[k] = start[k] + (goal[k] - start[k]) * blend


@kernel
def push_profile(peak: float, rise: float, hold: float, fall: float, t: float) -> float:
    """A person's push ``t`` s after it starts, N: a raised-cosine rise to ``peak`` over
    ``rise`` s, held ``hold`` s, a raised-cosine fall over ``fall`` s, then 0."""
    if t < 0.0:
        return 0.0
    if t < rise:
        return peak * 0.5 * (1.0 - np.cos(np.pi * t / rise))
    if t < rise + hold:
        return peak
    if t < rise + hold + fall:
        return peak * 0.5 * (1.0 + np.cos(np.pi * (t - rise - hold) / fall))
    return 0.0
