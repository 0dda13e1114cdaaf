"""A simulated haptic master modelled on the Force Dimension Sigma.7, held by a human hand.

The device (:class:`HapticDevice`) is a 6-DoF handle plus a grasp DoF, integrated at the
1 kHz tick (semi-implicit Euler) with its apparent mass, viscous and Coulomb friction,
mechanical stops at the workspace limits, and motors saturated at the device's force,
torque and grasp-force limits. The wrist is treated as three independent joints whose
angles are used as a rotation vector (a gimbal approximation, exact for small angles).

The operator's hand (:class:`HumanHandParams`) is a spring-damper between the hand's
target pose (the operator's action) and the handle, with the endpoint impedance of a
human arm holding a stylus, so the master's motor wrench really pushes back on the hand.

The master controller (seed eq. 5) is ``F_M = FIC_SHE + K_A F_FB``: the master-side FIC
pulling the handle to its rest pose (safety and haptic enhancement) plus the replica's
measured wrench, fed back through the channel and scaled by ``K_A``; the sum is
saturated at the motor limits.

All quantities are in the device frame (aligned with the world frame: the operator faces
the robots), SI units.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from controllers.cartesian_fic import CartesianFIC, cartesian_fic_kernel
from controllers.fic import FICAxisParams
from controllers.params import TaskSpaceGains
from controllers.validation import require_positive


@dataclass(frozen=True)
class HapticDeviceParams:
    """Sigma.7 facts (DESIGN.md section 4: the data sheet as commonly cited) and estimates.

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
        require_positive(self, ("stiffness", "damping", "rotational_stiffness", "rotational_damping", "finger_stiffness", "finger_damping"))


def _master_gains() -> TaskSpaceGains:
    """The authors' Sigma.7 values (DESIGN.md section 3): K_zeta 100 N/m, D 2.5 N s/m,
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
    """The master's controller, seed eq. 5.

    Attributes:
        she_gains: FIC_SHE, pulling the handle to its rest pose.
        feedback_scale: ``K_A`` per axis: the authors feed back 0.5 x the replica's force
            and 0.015 x its torque (the seed writes K_A = 1).
    """

    she_gains: TaskSpaceGains = field(default_factory=_master_gains)
    feedback_scale: tuple[float, ...] = (0.5, 0.5, 0.5, 0.015, 0.015, 0.015)

    def __post_init__(self) -> None:
        values = np.asarray(self.feedback_scale, dtype=np.float64)
        if values.shape != (6,) or not np.all(np.isfinite(values)) or np.any(values < 0.0):
            raise ValueError(f"MasterControlParams.feedback_scale needs six finite values >= 0, got {self.feedback_scale}")


FRICTION_SLIP_SPEED = 1.0e-3  # m/s or rad/s: Coulomb friction is regularised below it
# Rows of the packed per-DoF parameters (9, 7): DoFs x, y, z, rx, ry, rz, grasp.
_MASS, _VISCOUS, _COULOMB, _HAND_K, _HAND_D, _LIMIT, _FEEDBACK, _LIMIT_LOW, _SPARE = range(9)


@numba.njit(cache=True)
def _secant_tanh(v: float) -> float:
    """``tanh(|v|/v_s)/|v|`` (1/v_s at rest): Coulomb friction written as a damping."""
    speed = abs(v)
    if speed < 1e-9:
        return 1.0 / FRICTION_SLIP_SPEED
    return np.tanh(speed / FRICTION_SLIP_SPEED) / speed


@numba.njit(cache=True)
def _device_tick(state, hand_target, squeeze, replica_wrench, params, scalars, she_axis, she_continuous, she_state, out):  # type: ignore[no-untyped-def]
    """One tick of the handle and grasp under hand, FIC_SHE and fed-back wrench.

    state: (2, 7) positions and velocities of the 7 DoFs (x, y, z, rx, ry, rz, grasp);
    hand_target: (2, 6) the hand's target pose and rate; scalars: dt, force limit, torque
    limit, grasp force limit, grasp spring, workspace radius, finger stiffness, finger
    damping; out: (4, 6) hand, motor, SHE share, feedback share wrenches.
    """
    dt, f_limit, t_limit, g_limit, g_spring, radius, k_finger, d_finger = (
        scalars[0], scalars[1], scalars[2], scalars[3], scalars[4], scalars[5], scalars[6], scalars[7]
    )
    error = np.empty(6)
    velocity = np.empty(6)
    she = np.empty(6)
    for i in range(6):
        error[i] = -state[0, i]
        velocity[i] = state[1, i]
    cartesian_fic_kernel(error, velocity, she_axis, she_continuous, she_state, she)
    total = np.empty(6)
    for i in range(6):
        total[i] = she[i] + params[_FEEDBACK, i] * replica_wrench[i]
    norm_f = np.sqrt(total[0] ** 2 + total[1] ** 2 + total[2] ** 2)
    norm_t = np.sqrt(total[3] ** 2 + total[4] ** 2 + total[5] ** 2)
    scale_f = min(1.0, f_limit / max(norm_f, 1e-12))
    scale_t = min(1.0, t_limit / max(norm_t, 1e-12))
    for i in range(6):
        scale = scale_f if i < 3 else scale_t
        hand = params[_HAND_K, i] * (hand_target[0, i] - state[0, i]) + params[_HAND_D, i] * (hand_target[1, i] - state[1, i])
        out[0, i] = hand
        out[2, i] = scale * she[i]
        out[3, i] = scale * params[_FEEDBACK, i] * replica_wrench[i]
        out[1, i] = out[2, i] + out[3, i]
        # friction as a velocity-dependent damping, integrated implicitly (stable at 1 ms)
        m = params[_MASS, i]
        damping = params[_VISCOUS, i] + params[_COULOMB, i] * _secant_tanh(state[1, i])
        state[1, i] = (state[1, i] + dt * (hand + out[1, i]) / m) / (1.0 + dt * damping / m)
        state[0, i] += dt * state[1, i]
    # mechanical stops: the handle stays in the workspace; velocity into a stop is lost
    radial = np.sqrt(state[0, 0] ** 2 + state[0, 1] ** 2)
    if radial > radius:
        nx, ny = state[0, 0] / radial, state[0, 1] / radial
        state[0, 0], state[0, 1] = nx * radius, ny * radius
        outward = state[1, 0] * nx + state[1, 1] * ny
        if outward > 0.0:
            state[1, 0] -= outward * nx
            state[1, 1] -= outward * ny
    for i in range(2, 7):
        if state[0, i] > params[_LIMIT, i] or state[0, i] < params[_LIMIT_LOW, i]:
            state[0, i] = min(max(state[0, i], params[_LIMIT_LOW, i]), params[_LIMIT, i])
            state[1, i] = 0.0
    # grasp: the finger closes it (squeeze) or rests; the motor renders a return spring
    g, g_rate, travel = state[0, 6], state[1, 6], params[_LIMIT, 6]
    finger = -k_finger * g - d_finger * g_rate if squeeze else 0.0
    motor = min(g_spring * (travel - g), g_limit)
    m = params[_MASS, 6]
    damping = params[_VISCOUS, 6] + params[_COULOMB, 6] * _secant_tanh(g_rate)
    state[1, 6] = (g_rate + dt * (finger + motor) / m) / (1.0 + dt * damping / m)
    state[0, 6] = min(max(g + dt * state[1, 6], 0.0), travel)
    if state[0, 6] == 0.0 or state[0, 6] == travel:
        state[1, 6] = 0.0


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
        params = np.zeros((9, 7))
        params[_MASS] = [d.mass] * 3 + [d.inertia] * 3 + [d.grasp_mass]
        params[_VISCOUS] = [d.viscous_friction[0]] * 3 + [d.viscous_friction[1]] * 3 + [d.viscous_friction[2]]
        params[_COULOMB] = [d.coulomb_friction[0]] * 3 + [d.coulomb_friction[1]] * 3 + [d.coulomb_friction[2]]
        params[_HAND_K, :6] = [h.stiffness] * 3 + [h.rotational_stiffness] * 3
        params[_HAND_D, :6] = [h.damping] * 3 + [h.rotational_damping] * 3
        params[_LIMIT] = [d.workspace_radius, d.workspace_radius, d.workspace_half_height, *d.rotation_half_range, d.grasp_travel]
        params[_LIMIT_LOW] = -params[_LIMIT]
        params[_LIMIT_LOW, 6] = 0.0
        params[_FEEDBACK, :6] = self.control.feedback_scale
        self._params = params
        self._scalars = np.array(
            [dt, d.force_limit, d.torque_limit, d.grasp_force_limit, d.grasp_spring, d.workspace_radius, h.finger_stiffness, h.finger_damping]
        )
        self._state = np.zeros((2, 7))
        self._hand_target = np.zeros((2, 6))
        self._wrenches = np.zeros((4, 6))
        self.pose = self._state[0, :6]  # position (m), wrist angles as a rotation vector (rad)
        self.velocity = self._state[1, :6]
        self.hand_wrench, self.motor_wrench, self.she_wrench, self.feedback_wrench = self._wrenches
        self.reset()

    def reset(self) -> None:
        self._state[:] = 0.0
        self._state[0, 6] = self.device.grasp_travel  # grasp open at rest
        self._wrenches[:] = 0.0
        self.she.reset()

    @property
    def grasp(self) -> float:
        """Grasp opening, m (0 closed)."""
        return float(self._state[0, 6])

    @property
    def grasp_pressed(self) -> bool:
        """The grasp DoF is squeezed past half its travel."""
        return self._state[0, 6] < 0.5 * self.device.grasp_travel

    def tick(self, hand_pose: np.ndarray, hand_velocity: np.ndarray, squeeze: bool, replica_wrench: np.ndarray) -> None:
        """Advance one tick.

        Args:
            hand_pose: the hand's target pose (6), device frame.
            hand_velocity: its rate (6).
            squeeze: the finger closes the grasp DoF (True) or lets it open.
            replica_wrench: the replica's measured wrench as received through the channel
                (6, world = device axes), N and N m.
        """
        self._hand_target[0] = hand_pose
        self._hand_target[1] = hand_velocity
        _device_tick(
            self._state, self._hand_target, squeeze, replica_wrench, self._params, self._scalars,
            *self.she.kernel_arguments(), self._wrenches,
        )  # fmt: skip
