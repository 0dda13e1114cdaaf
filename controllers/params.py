"""Controller parameters: dataclasses with validation; defaults are the authors' Panda values.

Source of the defaults: the authors' public libfranka code for the Panda (Babarahmati et
al.; see ``docs/parameters.md``). Task-space axes are ordered (x, y, z, rx, ry, rz) in the world frame, which is
also each arm's base frame (both bases are mounted without rotation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from controllers.fic import (
    AXIS_BETA,
    AXIS_DAMPING,
    AXIS_ERROR_DB,
    AXIS_F_MAX,
    AXIS_K_ZETA,
    AXIS_RATE_DB,
    AXIS_X_B,
    CONVERGENCE_VARIANTS,
    N_AXIS_ROWS,
    FICAxisParams,
    law_is_passive,
)

# Panda facts (Franka data sheet; also the URDF's effort limits).
PANDA_TORQUE_LIMITS = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)  # N m, joints 1-7
PANDA_TORQUE_RATE_LIMIT = 1000.0  # N m/s per joint (libfranka)
# Home posture used by franka_ros and the example-robot-data SRDF ("default" state), rad.
PANDA_HOME = (0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398)

# What the task-space damping acts on (TaskSpaceGains.damping_on).
DAMPING_ON = ("velocity", "velocity_error")

_TRANSLATION = FICAxisParams(k_zeta=100.0, x_b=0.05, f_max=17.5)  # N/m, m, N
_ROTATION = FICAxisParams(k_zeta=5.0, x_b=0.785, f_max=20.0)  # N m/rad, rad, N m
_ROTATION_X = FICAxisParams(k_zeta=5.0, x_b=0.785, f_max=30.0)  # authors: 30 N m about x


def _default_axes() -> tuple[FICAxisParams, ...]:
    return (_TRANSLATION, _TRANSLATION, _TRANSLATION, _ROTATION_X, _ROTATION, _ROTATION)


def _check_vector(name: str, values: tuple[float, ...], size: int, positive: bool = False) -> None:
    if len(values) != size:
        raise ValueError(f"{name} needs {size} values, got {len(values)}")
    for v in values:
        if not math.isfinite(v) or v < 0.0 or (positive and v == 0.0):
            kind = "> 0" if positive else ">= 0"
            raise ValueError(f"{name} values must be finite and {kind}, got {values}")


@dataclass(frozen=True)
class TaskSpaceGains:
    """Per-axis stiffness law, damping and FIC phase dead-bands.

    Attributes:
        axes: six FICAxisParams (x, y, z, rx, ry, rz). IC uses only their ``k_zeta``.
        damping: task-space damping D, N s/m (translation) and N m s/rad (rotation).
        error_deadband: |e| below which a divergence is not switched to convergence (m, rad):
            1 mm and 0.01 rad (the authors' code uses 0.01 in mixed units).
        rate_deadband: |de/dt| below which the phase is held (m/s, rad/s): the authors' 0.25
            m/s on translation, 0.01 rad/s on rotation. Against the Panda's joint friction a
            smaller one lets the FIC stall at the convergence attractor ``e_max/2`` (the
            evidence: ``benchmarks.deadband_sweep``, docs/fic.md).
        convergence: "energy" (paper eq. 1, default) or "continuous" (later variant).
        law: "passive" (default: a growing error inside ``e_max`` keeps the convergence
            field, and the energy form saturates at ``F_max``; see :mod:`controllers.fic`)
            or "paper" (the law as printed, which can return more energy than it stored).
        damping_on: "velocity" (default: ``-D xdot``, the paper's eq. 4, which also brakes
            a moving set-point's tracking) or "velocity_error" (``D (xdot_d - xdot)``, the
            usual form for tracking, with the path's twist ``xdot_d``). The OSC's ``k_d``
            follows the same choice.
    """

    axes: tuple[FICAxisParams, ...] = field(default_factory=_default_axes)
    damping: tuple[float, ...] = (2.5, 2.5, 2.5, 1.25, 1.25, 1.25)
    error_deadband: tuple[float, ...] = (1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2)
    rate_deadband: tuple[float, ...] = (0.25, 0.25, 0.25, 1e-2, 1e-2, 1e-2)
    convergence: str = "energy"
    law: str = "passive"
    damping_on: str = "velocity"

    def __post_init__(self) -> None:
        if len(self.axes) != 6 or not all(isinstance(a, FICAxisParams) for a in self.axes):
            raise ValueError("TaskSpaceGains.axes needs six FICAxisParams (x, y, z, rx, ry, rz)")
        _check_vector("TaskSpaceGains.damping", self.damping, 6)
        _check_vector("TaskSpaceGains.error_deadband", self.error_deadband, 6)
        _check_vector("TaskSpaceGains.rate_deadband", self.rate_deadband, 6)
        if self.convergence not in CONVERGENCE_VARIANTS:
            raise ValueError(f"unknown FIC convergence variant {self.convergence!r}; choose one of {CONVERGENCE_VARIANTS}")
        law_is_passive(self.law)
        if self.damping_on not in DAMPING_ON:
            raise ValueError(f"unknown damping_on {self.damping_on!r}; choose one of {DAMPING_ON}")

    def packed_axes(self) -> np.ndarray:
        """The per-axis parameters as one contiguous (N_AXIS_ROWS, 6) array, rows ``AXIS_*``:
        K_zeta, x_b, F_max, beta, D, error and rate dead-bands (SI, per axis)."""
        packed = np.empty((N_AXIS_ROWS, 6))
        packed[AXIS_K_ZETA] = [a.k_zeta for a in self.axes]
        packed[AXIS_X_B] = [a.x_b for a in self.axes]
        packed[AXIS_F_MAX] = [a.f_max for a in self.axes]
        packed[AXIS_BETA] = [a.beta for a in self.axes]
        packed[AXIS_DAMPING] = self.damping
        packed[AXIS_ERROR_DB] = self.error_deadband
        packed[AXIS_RATE_DB] = self.rate_deadband
        return packed

    @property
    def continuous(self) -> bool:
        """Whether the continuous-at-switch convergence variant is selected."""
        return self.convergence == "continuous"

    @property
    def passive(self) -> bool:
        """Whether the passive law is selected (else the paper's law as printed)."""
        return self.law == "passive"

    @property
    def damps_velocity_error(self) -> bool:
        """Whether the damping acts on ``xdot - xdot_d`` (else on ``xdot``)."""
        return self.damping_on == "velocity_error"


@dataclass(frozen=True)
class NullSpaceParams:
    """Null-space posture torque ``tau_null = kp (q0 - q) - kd qdot`` (authors' Panda values).

    Attributes:
        kp: posture stiffness, N m/rad.
        kd: posture damping, N m s/rad.
        posture: q0, rad (7 joints).
    """

    kp: float = 50.0
    kd: float = 5.0
    posture: tuple[float, ...] = PANDA_HOME

    def __post_init__(self) -> None:
        _check_vector("NullSpaceParams.kp/kd", (self.kp, self.kd), 2)
        if len(self.posture) != 7 or not all(math.isfinite(q) for q in self.posture):
            raise ValueError(f"NullSpaceParams.posture needs 7 finite joint angles, got {self.posture}")


@dataclass(frozen=True)
class TorqueLimits:
    """Joint torque clamp (N m) and torque-rate clamp (N m/s), as on the real Panda."""

    torque: tuple[float, ...] = PANDA_TORQUE_LIMITS
    rate: float = PANDA_TORQUE_RATE_LIMIT

    def __post_init__(self) -> None:
        _check_vector("TorqueLimits.torque", self.torque, 7, positive=True)
        _check_vector("TorqueLimits.rate", (self.rate,), 1, positive=True)


@dataclass(frozen=True)
class EnergyTankParams:
    """The energy tank of each arm of the VIC (``controller="vic_tank"``,
    :mod:`controllers.energy_tank`), J.

    Attributes:
        bound: T_max, the most the tank holds, and so the most the variable stiffness can
            hand out before the damping has dissipated more: 1 J (a choice). With the
            authors' gains that covers the variable part's energy after a 10 cm
            translational excursion (0.56 J), not after a 45 degree rotational one (2.0 J
            about y or z), so the tank binds on large rotations first.
        floor: T_min, below which nothing is drawn (Ferraguti et al.'s epsilon, which keeps
            ``x_t = sqrt(2T)`` away from 0): 0.01 J.
        initial: the tank's energy at reset: full, 1 J.
    """

    bound: float = 1.0
    floor: float = 0.01
    initial: float = 1.0

    def __post_init__(self) -> None:
        _check_vector("EnergyTankParams (bound, floor, initial)", (self.bound, self.floor, self.initial), 3)
        if self.floor <= 0.0:
            raise ValueError(f"EnergyTankParams.floor must be > 0 (the tank state x_t = sqrt(2 T) stays away from 0), got {self.floor}")
        if self.bound <= self.floor:
            raise ValueError(
                f"EnergyTankParams: an empty tank: bound {self.bound} J <= floor {self.floor} J leaves nothing to draw; "
                "use controller='ic' for a constant impedance"
            )
        if not self.floor <= self.initial <= self.bound:
            raise ValueError(f"EnergyTankParams.initial must lie in [floor, bound] = [{self.floor}, {self.bound}] J, got {self.initial}")


@dataclass(frozen=True)
class ImpedanceRange:
    """What an operator may command per axis under ``action_mode="via_point_impedance"``
    (VICES, Martin-Martin et al., IROS 2019): a stiffness K_zeta and a damping ratio.

    Attributes:
        stiffness_low, stiffness_high: per axis (x, y, z, rx, ry, rz), N/m and N m/rad: the
            authors' 100 N/m and 5 N m/rad divided and multiplied by 3. The action maps
            onto it logarithmically, so 0 asks for the authors' value. The FIC's law needs
            ``K_zeta < F_max/x_b - 1`` on every axis (349 N/m, 24.5 N m/rad with the
            authors' values): :meth:`ControllerParams.check_impedance_range`.
        damping_ratio_low, damping_ratio_high: zeta, mapped linearly; the damping is
            ``2 zeta sqrt(K_zeta m_i)`` from the arm's apparent mass along the axis, the
            other axes free, at the posture (the OSC's ``k_d`` likewise).
    """

    stiffness_low: tuple[float, ...] = (100.0 / 3.0,) * 3 + (5.0 / 3.0,) * 3
    stiffness_high: tuple[float, ...] = (300.0,) * 3 + (15.0,) * 3
    damping_ratio_low: float = 0.1
    damping_ratio_high: float = 1.0

    def __post_init__(self) -> None:
        _check_vector("ImpedanceRange.stiffness_low", self.stiffness_low, 6, positive=True)
        _check_vector("ImpedanceRange.stiffness_high", self.stiffness_high, 6, positive=True)
        _check_vector("ImpedanceRange damping ratios", (self.damping_ratio_low, self.damping_ratio_high), 2, positive=True)
        if any(lo > hi for lo, hi in zip(self.stiffness_low, self.stiffness_high, strict=True)):
            raise ValueError(f"ImpedanceRange: stiffness_low {self.stiffness_low} exceeds stiffness_high {self.stiffness_high}")
        if self.damping_ratio_low > self.damping_ratio_high:
            raise ValueError(f"ImpedanceRange: damping_ratio_low {self.damping_ratio_low} > damping_ratio_high {self.damping_ratio_high}")


@dataclass(frozen=True)
class ControllerParams:
    """Everything a task-space interaction controller needs; one set serves every task."""

    gains: TaskSpaceGains = field(default_factory=TaskSpaceGains)
    null_space: NullSpaceParams = field(default_factory=NullSpaceParams)
    limits: TorqueLimits = field(default_factory=TorqueLimits)
    tank: EnergyTankParams = field(default_factory=EnergyTankParams)
    impedance: ImpedanceRange = field(default_factory=ImpedanceRange)

    def check_impedance_range(self) -> None:
        """Raise ValueError unless every stiffness of ``impedance`` keeps the FIC's law
        defined with these gains (``K_zeta < F_max/x_b - 1``); checked where impedance is
        commanded (``action_mode="via_point_impedance"``)."""
        for i, (axis, high) in enumerate(zip(self.gains.axes, self.impedance.stiffness_high, strict=True)):
            if high >= axis.f_max / axis.x_b - 1.0:
                raise ValueError(
                    f"ImpedanceRange.stiffness_high[{i}] = {high} must stay below F_max/x_b - 1 = {axis.f_max / axis.x_b - 1.0:.6g} "
                    "(beyond it the FIC's beta = ln(F_max/x_b - K_zeta)/x_b^2 is not positive); narrow the range"
                )
