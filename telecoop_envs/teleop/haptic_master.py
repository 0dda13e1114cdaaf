"""A simulated haptic master modelled on the Force Dimension Sigma.7, held by a human hand.

The device (:class:`HapticDevice`) is a 6-DoF handle plus a grasp DoF, integrated at the
1 kHz tick (semi-implicit Euler) with its apparent mass, viscous and Coulomb friction,
mechanical stops at the workspace limits, and motors saturated at the device's force,
torque and grasp-force limits. The wrist is treated as three independent joints whose
angles are used as a rotation vector (a gimbal approximation, exact for small angles).

The operator's hand (:class:`HumanHandParams`) is a spring-damper between the hand's
target pose (the operator's action) and the handle, with the endpoint impedance of a
human arm holding a stylus, so the master's motor wrench really pushes back on the hand.

The master controller (paper eq. 5) is ``F_M = FIC_SHE + K_A F_FB``: the master-side FIC
pulling the handle to its rest pose (safety and haptic enhancement) plus the replica's
measured wrench, fed back through the channel and scaled by ``K_A``; the sum is
saturated at the motor limits.

All quantities are in the device frame (aligned with the world frame: the operator faces
the robots), SI units.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.cartesian_fic import CartesianFIC, cartesian_fic_kernel
from controllers.compiled import kernel
from controllers.fic import FICAxisParams
from controllers.params import TaskSpaceGains
from controllers.validation import require_positive


@dataclass(frozen=True)
class HapticDeviceParams:
    """Sigma.7 facts (the manufacturer's data sheet as commonly cited, see docs/parameters.md) and estimates.

    Attributes:
        workspace_radius: translation workspace, a vertical cylinder of 190 mm diameter, m.
        workspace_half_height: ... and 130 mm height, m.
        rotation_half_range: wrist range 235 x 140 x 200 deg, as +- half-ranges, rad.
        grasp_travel: grasp DoF travel, m (25 mm).
        force_limit: continuous motor force, N (20 N).
        torque_limit: continuous motor torque, N m (0.4 N m).
        grasp_force_limit: grasp motor force, N (8 N).
        mass: apparent translational mass of the handle, kg (estimate for a delta-type
            parallel structure; not in the data sheet).
        inertia: apparent rotational inertia of the wrist, kg m^2 (estimate).
        grasp_mass: apparent mass of the grasp DoF, kg (estimate).
        viscous_friction: translational / rotational / grasp viscous friction, N s/m,
            N m s/rad, N s/m (estimates: low-friction capstan drives).
        coulomb_friction: translational / rotational / grasp Coulomb friction, N, N m, N
            (estimates).
        grasp_spring: stiffness of the grasp's return spring rendered by its motor, N/m.
    """

    workspace_radius: float = 0.095
    workspace_half_height: float = 0.065
    rotation_half_range: tuple[float, float, float] = (np.radians(117.5), np.radians(70.0), np.radians(100.0))
    grasp_travel: float = 0.025
    force_limit: float = 20.0
    torque_limit: float = 0.4
    grasp_force_limit: float = 8.0
    mass: float = 0.5
    inertia: float = 2.0e-4
    grasp_mass: float = 0.02
    viscous_friction: tuple[float, float, float] = (0.5, 2.0e-3, 0.5)
    coulomb_friction: tuple[float, float, float] = (0.15, 3.0e-3, 0.05)
    grasp_spring: float = 100.0

    def __post_init__(self) -> None:
        scalars = ("workspace_radius", "workspace_half_height", "grasp_travel", "force_limit", "torque_limit",
                   "grasp_force_limit", "mass", "inertia", "grasp_mass", "grasp_spring")  # fmt: skip
        require_positive(self, scalars)
        for name in ("rotation_half_range", "viscous_friction", "coulomb_friction"):
            values = np.asarray(getattr(self, name), dtype=np.float64)
            if values.shape != (3,) or not np.all(np.isfinite(values)) or np.any(values < 0.0):
                raise ValueError(f"HapticDeviceParams.{name} needs three finite values >= 0, got {getattr(self, name)}")

    @property
    def workspace_box(self) -> np.ndarray:
        """Half-extents of the box around the workspace cylinder, m."""
        return np.array([self.workspace_radius, self.workspace_radius, self.workspace_half_height])


@dataclass(frozen=True)
class HumanHandParams:
    """The operator's hand holding the handle: a spring-damper to the hand's target.

    Attributes:
        stiffness: translational endpoint stiffness, N/m. Human arm endpoint stiffness in
            posture control is 200-800 N/m (Mussa-Ivaldi, Hogan and Bizzi 1985); a relaxed
            grip on a stylus is at the low end.
        damping: translational endpoint damping, N s/m (5-20 N s/m, Tsuji et al. 1995).
        rotational_stiffness: wrist and finger grip about the handle, N m/rad (estimate;
            wrist stiffness is ~1-5 N m/rad, a fingertip grip less).
        rotational_damping: N m s/rad (estimate).
        finger_stiffness: finger on the grasp DoF, N/m (estimate).
        finger_damping: N s/m (estimate).
    """

    stiffness: float = 300.0
    damping: float = 8.0
    rotational_stiffness: float = 0.5
    rotational_damping: float = 0.01
    finger_stiffness: float = 500.0
    finger_damping: float = 2.0

    def __post_init__(self) -> None:
        require_positive(self, ("stiffness", "rotational_stiffness", "finger_stiffness"))
        # zero damping is allowed: a stability test of the loop without the hand's damping
        require_positive(self, ("damping", "rotational_damping", "finger_damping"), allow_zero=True)


def _master_gains() -> TaskSpaceGains:
    """The authors' Sigma.7 values (their public code, see docs/parameters.md): K_zeta 100 N/m, D 2.5 N s/m,
    F_max 15 N; rotation K_zeta 0.1 N m/rad, D 0.01 N m s/rad, tau_max 0.2 N m. They give no
    x_b for the master; 4 cm keeps the FIC inside the 9.5 cm workspace, and 0.1 rad is
    needed in rotation (F_max/x_b - K_zeta must exceed 1)."""
    translation = FICAxisParams(k_zeta=100.0, x_b=0.04, f_max=15.0)
    rotation = FICAxisParams(k_zeta=0.1, x_b=0.1, f_max=0.2)
    return TaskSpaceGains(
        axes=(translation,) * 3 + (rotation,) * 3,
        damping=(2.5, 2.5, 2.5, 0.01, 0.01, 0.01),
    )


@dataclass(frozen=True)
class MasterControlParams:
    """The master's controller, paper eq. 5.

    Attributes:
        she_gains: FIC_SHE, pulling the handle to its rest pose.
        feedback_scale: ``K_A`` per axis: the authors feed back 0.5 x the replica's force
            and 0.015 x its torque (the paper writes K_A = 1).
    """

    she_gains: TaskSpaceGains = field(default_factory=_master_gains)
    feedback_scale: tuple[float, ...] = (0.5, 0.5, 0.5, 0.015, 0.015, 0.015)

    def __post_init__(self) -> None:
        values = np.asarray(self.feedback_scale, dtype=np.float64)
        if values.shape != (6,) or not np.all(np.isfinite(values)) or np.any(values < 0.0):
            raise ValueError(f"MasterControlParams.feedback_scale needs six finite values >= 0, got {self.feedback_scale}")


FRICTION_SLIP_SPEED = 1.0e-3  # m/s or rad/s: Coulomb friction is regularised below it
# Packed arrays of the compiled device tick. DoF columns: x, y, z, rx, ry, rz, grasp.
GRASP = 6
# Rows of the per-DoF parameters (N_DOF_ROWS, 7).
DOF_MASS, DOF_VISCOUS, DOF_COULOMB, DOF_HAND_K, DOF_HAND_D, DOF_LIMIT_HIGH, DOF_FEEDBACK, DOF_LIMIT_LOW, N_DOF_ROWS = range(9)
# Entries of the scalar parameters (N_SCALARS,).
(
    SC_DT,  # s
    SC_FORCE_LIMIT,  # N
    SC_TORQUE_LIMIT,  # N m
    SC_GRASP_FORCE_LIMIT,  # N
    SC_GRASP_SPRING,  # N/m
    SC_WORKSPACE_RADIUS,  # m
    SC_FINGER_STIFFNESS,  # N/m
    SC_FINGER_DAMPING,  # N s/m
    N_SCALARS,
) = range(9)
# Rows of the state (N_STATE_ROWS, 7) and of the hand target (N_STATE_ROWS, 6).
ROW_POSITION, ROW_VELOCITY, N_STATE_ROWS = range(3)
# Rows of the wrench outputs (N_WRENCH_ROWS, 6).
W_HAND, W_MOTOR, W_SHE, W_FEEDBACK, N_WRENCH_ROWS = range(5)


@kernel
def _secant_tanh(v: float) -> float:
    """``tanh(|v|/v_s)/|v|`` (1/v_s at rest): Coulomb friction written as a damping."""
    speed = abs(v)
    if speed < 1e-9:
        return 1.0 / FRICTION_SLIP_SPEED
    return np.tanh(speed / FRICTION_SLIP_SPEED) / speed


@kernel
def motor_wrench(
    state: np.ndarray, replica_wrench: np.ndarray, params: np.ndarray, scalars: np.ndarray,
    she_axis: np.ndarray, she_continuous: bool, she_passive: bool, she_state: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """``F_M = FIC_SHE + K_A F_FB``, saturated at the motor limits, into ``out`` rows
    ``W_MOTOR`` (total), ``W_SHE`` and ``W_FEEDBACK`` (its two scaled shares)."""
    error = np.empty(6)
    velocity = np.empty(6)
    she = np.empty(6)
    for i in range(6):
        error[i] = -state[ROW_POSITION, i]
        velocity[i] = state[ROW_VELOCITY, i]
    cartesian_fic_kernel(error, velocity, she_axis, she_continuous, she_passive, she_state, she)
    total = np.empty(6)
    for i in range(6):
        total[i] = she[i] + params[DOF_FEEDBACK, i] * replica_wrench[i]
    norm_f = np.sqrt(total[0] ** 2 + total[1] ** 2 + total[2] ** 2)
    norm_t = np.sqrt(total[3] ** 2 + total[4] ** 2 + total[5] ** 2)
    scale_f = min(1.0, scalars[SC_FORCE_LIMIT] / max(norm_f, 1e-12))
    scale_t = min(1.0, scalars[SC_TORQUE_LIMIT] / max(norm_t, 1e-12))
    for i in range(6):
        scale = scale_f if i < 3 else scale_t
        out[W_SHE, i] = scale * she[i]
        out[W_FEEDBACK, i] = scale * params[DOF_FEEDBACK, i] * replica_wrench[i]
        out[W_MOTOR, i] = out[W_SHE, i] + out[W_FEEDBACK, i]


@kernel
def _apply_stops(state: np.ndarray, params: np.ndarray, radius: float) -> None:
    """Mechanical stops: the handle stays in the workspace; velocity into a stop is lost."""
    radial = np.sqrt(state[ROW_POSITION, 0] ** 2 + state[ROW_POSITION, 1] ** 2)
    if radial > radius:
        nx, ny = state[ROW_POSITION, 0] / radial, state[ROW_POSITION, 1] / radial
        state[ROW_POSITION, 0], state[ROW_POSITION, 1] = nx * radius, ny * radius
        outward = state[ROW_VELOCITY, 0] * nx + state[ROW_VELOCITY, 1] * ny
        if outward > 0.0:
            state[ROW_VELOCITY, 0] -= outward * nx
            state[ROW_VELOCITY, 1] -= outward * ny
    for i in range(2, 7):
        if state[ROW_POSITION, i] > params[DOF_LIMIT_HIGH, i] or state[ROW_POSITION, i] < params[DOF_LIMIT_LOW, i]:
            state[ROW_POSITION, i] = min(max(state[ROW_POSITION, i], params[DOF_LIMIT_LOW, i]), params[DOF_LIMIT_HIGH, i])
            state[ROW_VELOCITY, i] = 0.0


@kernel
def _grasp_tick(state: np.ndarray, squeeze: bool, params: np.ndarray, scalars: np.ndarray) -> None:
    """The grasp DoF: the finger closes it (squeeze) or rests; the motor renders a return
    spring, saturated at the grasp force limit."""
    dt = scalars[SC_DT]
    g, g_rate, travel = state[ROW_POSITION, GRASP], state[ROW_VELOCITY, GRASP], params[DOF_LIMIT_HIGH, GRASP]
    finger = -scalars[SC_FINGER_STIFFNESS] * g - scalars[SC_FINGER_DAMPING] * g_rate if squeeze else 0.0
    motor = min(scalars[SC_GRASP_SPRING] * (travel - g), scalars[SC_GRASP_FORCE_LIMIT])
    m = params[DOF_MASS, GRASP]
    damping = params[DOF_VISCOUS, GRASP] + params[DOF_COULOMB, GRASP] * _secant_tanh(g_rate)
    state[ROW_VELOCITY, GRASP] = (g_rate + dt * (finger + motor) / m) / (1.0 + dt * damping / m)
    state[ROW_POSITION, GRASP] = min(max(g + dt * state[ROW_VELOCITY, GRASP], 0.0), travel)
    if state[ROW_POSITION, GRASP] == 0.0 or state[ROW_POSITION, GRASP] == travel:
        state[ROW_VELOCITY, GRASP] = 0.0


@kernel
def device_tick(
    state: np.ndarray, hand_target: np.ndarray, squeeze: bool, replica_wrench: np.ndarray, params: np.ndarray,
    scalars: np.ndarray, she_axis: np.ndarray, she_continuous: bool, she_passive: bool, she_state: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """One tick of the handle and grasp under hand, FIC_SHE and fed-back wrench.

    Args:
        state: (N_STATE_ROWS, 7) positions and velocities of the 7 DoFs; updated.
        hand_target: (N_STATE_ROWS, 6) the hand's target pose and rate.
        squeeze: the finger closes the grasp.
        replica_wrench: (6) the wrench received from the replica, N and N m.
        params: (N_DOF_ROWS, 7) per-DoF parameters, rows ``DOF_*``.
        scalars: (N_SCALARS,) entries ``SC_*``.
        she_axis, she_continuous, she_passive, she_state: FIC_SHE (:class:`CartesianFICArrays`).
        out: (N_WRENCH_ROWS, 6) hand, motor, SHE share and feedback share wrenches.
    """
    dt = scalars[SC_DT]
    motor_wrench(state, replica_wrench, params, scalars, she_axis, she_continuous, she_passive, she_state, out)
    for i in range(6):
        hand = params[DOF_HAND_K, i] * (hand_target[ROW_POSITION, i] - state[ROW_POSITION, i]) + params[DOF_HAND_D, i] * (
            hand_target[ROW_VELOCITY, i] - state[ROW_VELOCITY, i]
        )
        out[W_HAND, i] = hand
        # friction as a velocity-dependent damping, integrated implicitly (stable at 1 ms)
        m = params[DOF_MASS, i]
        damping = params[DOF_VISCOUS, i] + params[DOF_COULOMB, i] * _secant_tanh(state[ROW_VELOCITY, i])
        state[ROW_VELOCITY, i] = (state[ROW_VELOCITY, i] + dt * (hand + out[W_MOTOR, i]) / m) / (1.0 + dt * damping / m)
        state[ROW_POSITION, i] += dt * state[ROW_VELOCITY, i]
    _apply_stops(state, params, scalars[SC_WORKSPACE_RADIUS])
    _grasp_tick(state, squeeze, params, scalars)


@kernel
def grasp_is_pressed(state: np.ndarray, params: np.ndarray) -> bool:
    """The grasp DoF is squeezed past half its travel."""
    return state[ROW_POSITION, GRASP] < 0.5 * params[DOF_LIMIT_HIGH, GRASP]


@kernel
def held_device_tick(
    state: np.ndarray, hand_target: np.ndarray, hand_pose: np.ndarray, hand_rate: np.ndarray, squeeze: bool,
    replica_wrench: np.ndarray, params: np.ndarray, scalars: np.ndarray, she_axis: np.ndarray, she_continuous: bool,
    she_passive: bool, she_state: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """:func:`device_tick` with the hand's target set to ``hand_pose`` (6) and ``hand_rate`` (6)."""
    for i in range(6):
        hand_target[ROW_POSITION, i] = hand_pose[i]
        hand_target[ROW_VELOCITY, i] = hand_rate[i]
    device_tick(state, hand_target, squeeze, replica_wrench, params, scalars, she_axis, she_continuous, she_passive, she_state, out)


class HapticDevice:
    """State and 1 kHz dynamics of the handle, its grasp DoF and the hand holding it.

    ``pose``, ``velocity`` (6 each), ``hand_wrench``, ``motor_wrench`` (F_M, saturated),
    ``she_wrench`` and ``feedback_wrench`` (its two shares) are views of packed buffers the
    compiled tick updates in place.
    """

    def __init__(
        self,
        device: HapticDeviceParams | None = None,
        hand: HumanHandParams | None = None,
        control: MasterControlParams | None = None,
        dt: float = 0.001,
    ) -> None:
        self.device = d = HapticDeviceParams() if device is None else device
        self.hand = h = HumanHandParams() if hand is None else hand
        self.control = MasterControlParams() if control is None else control
        self.dt = float(dt)
        self.she = CartesianFIC(self.control.she_gains)
        params = np.zeros((N_DOF_ROWS, 7))
        params[DOF_MASS] = [d.mass] * 3 + [d.inertia] * 3 + [d.grasp_mass]
        params[DOF_VISCOUS] = [d.viscous_friction[0]] * 3 + [d.viscous_friction[1]] * 3 + [d.viscous_friction[2]]
        params[DOF_COULOMB] = [d.coulomb_friction[0]] * 3 + [d.coulomb_friction[1]] * 3 + [d.coulomb_friction[2]]
        params[DOF_HAND_K, :6] = [h.stiffness] * 3 + [h.rotational_stiffness] * 3
        params[DOF_HAND_D, :6] = [h.damping] * 3 + [h.rotational_damping] * 3
        params[DOF_LIMIT_HIGH] = [d.workspace_radius, d.workspace_radius, d.workspace_half_height, *d.rotation_half_range, d.grasp_travel]
        params[DOF_LIMIT_LOW] = -params[DOF_LIMIT_HIGH]
        params[DOF_LIMIT_LOW, GRASP] = 0.0
        params[DOF_FEEDBACK, :6] = self.control.feedback_scale
        self._params = params
        scalars = np.zeros(N_SCALARS)
        scalars[SC_DT] = dt
        scalars[SC_FORCE_LIMIT], scalars[SC_TORQUE_LIMIT], scalars[SC_GRASP_FORCE_LIMIT] = (
            d.force_limit,
            d.torque_limit,
            d.grasp_force_limit,
        )
        scalars[SC_GRASP_SPRING], scalars[SC_WORKSPACE_RADIUS] = d.grasp_spring, d.workspace_radius
        scalars[SC_FINGER_STIFFNESS], scalars[SC_FINGER_DAMPING] = h.finger_stiffness, h.finger_damping
        self._scalars = scalars
        self._state = np.zeros((N_STATE_ROWS, 7))
        self._hand_target = np.zeros((N_STATE_ROWS, 6))
        self._wrenches = np.zeros((N_WRENCH_ROWS, 6))
        self.pose = self._state[ROW_POSITION, :6]  # position (m), wrist angles as a rotation vector (rad)
        self.velocity = self._state[ROW_VELOCITY, :6]
        self.hand_wrench = self._wrenches[W_HAND]
        self.motor_wrench = self._wrenches[W_MOTOR]
        self.she_wrench = self._wrenches[W_SHE]
        self.feedback_wrench = self._wrenches[W_FEEDBACK]
        self.reset()

    def reset(self) -> None:
        self._state[:] = 0.0
        self._state[ROW_POSITION, GRASP] = self.device.grasp_travel  # grasp open at rest
        self._wrenches[:] = 0.0
        self.she.reset()

    @property
    def feedback_gain(self) -> np.ndarray:
        """(6,) ``K_A``: the fed-back wrench is rendered as ``K_A F_FB`` (before the motors' limits)."""
        return self._params[DOF_FEEDBACK, :6]

    @property
    def grasp(self) -> float:
        """Grasp opening, m (0 closed)."""
        return float(self._state[ROW_POSITION, GRASP])

    @property
    def grasp_pressed(self) -> bool:
        """The grasp DoF is squeezed past half its travel."""
        return bool(grasp_is_pressed(self._state, self._params))

    def tick(self, hand_pose: np.ndarray, hand_velocity: np.ndarray, squeeze: bool, replica_wrench: np.ndarray) -> None:
        """Advance one tick.

        Args:
            hand_pose: the hand's target pose (6), device frame.
            hand_velocity: its rate (6).
            squeeze: the finger closes the grasp DoF (True) or lets it open.
            replica_wrench: the replica's measured wrench as received through the channel
                (6, world = device axes), N and N m.
        """
        axis, continuous, passive, she_state = self.she.arrays
        held_device_tick(
            self._state, self._hand_target, hand_pose, hand_velocity, squeeze, replica_wrench, self._params, self._scalars,
            axis, continuous, passive, she_state, self._wrenches,
        )  # fmt: skip

    @property
    def tick_arrays(self) -> tuple[Any, ...]:
        """The device's arrays as :func:`~telecoop_envs.teleop.haptic_tick.simulated_master`
        takes them: the state, the hand target, the parameters, scalars, FIC_SHE's arrays
        and the wrench outputs."""
        return (self._state, self._hand_target, self._params, self._scalars, *self.she.arrays, self._wrenches)
