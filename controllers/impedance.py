"""Task-space interaction controllers: FIC (seed eq. 4) and classic IC (seed eq. 10).

Both share one structure and one compiled kernel::

    tau = J^T (F(e) - D xdot) + F_ND + (I - J^T (J J^T)^-1 J) tau_null
    tau_null = kp (q0 - q) - kd qdot

with ``e = (x_d - x, log(R_d R^T))`` in the world frame, ``F_ND`` the nonlinear effects
(gravity + Coriolis), then a torque-rate clamp (N m/s, applied per tick) and a joint
torque clamp. They differ only in the per-axis wrench law ``F(e)``: constant stiffness
``K_zeta e`` for IC, the stateful fractal law of :mod:`controllers.fic` for FIC.

The kernel loops over arms; each arm has its own state and reads only its own rows, so
two arms are two independent controllers that happen to run in one call.
"""

from __future__ import annotations

import numba
import numpy as np

from controllers.fic import DIVERGENCE, fic_axis_update
from controllers.params import ControllerParams
from controllers.so3 import orientation_error_into
from controllers.state import ARM_DOF, RobotState, TaskReference

LAW_CONSTANT = 0
LAW_FIC = 1
# Tikhonov term on J J^T (m^2): keeps the projector defined at a kinematic singularity.
JJT_REGULARISATION = 1e-8


@numba.njit(cache=True)
def _solve_spd_6(A: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """Solve A out = b for a symmetric positive-definite 6x6 A (Cholesky, in place on A)."""
    n = 6
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * out[k]
        out[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= A[k, i] * out[k]
        out[i] = s / A[i, i]


@numba.njit(cache=True)
def task_space_torque_kernel(
    law: int,
    continuous: bool,
    qpos: np.ndarray,
    qvel: np.ndarray,
    bias: np.ndarray,
    site_pos: np.ndarray,
    site_mat: np.ndarray,
    jacobian: np.ndarray,
    qpos_index: np.ndarray,
    dof_index: np.ndarray,
    site_index: np.ndarray,
    x_d: np.ndarray,
    R_d: np.ndarray,
    twist_d: np.ndarray,
    k_zeta: np.ndarray,
    x_b: np.ndarray,
    f_max: np.ndarray,
    beta: np.ndarray,
    damping: np.ndarray,
    error_deadband: np.ndarray,
    rate_deadband: np.ndarray,
    posture: np.ndarray,
    null_kp: float,
    null_kd: float,
    torque_limit: np.ndarray,
    max_torque_step: float,
    e_max: np.ndarray,
    phase: np.ndarray,
    tau: np.ndarray,
    error: np.ndarray,
    wrench: np.ndarray,
    ctrl: np.ndarray,
    ctrl_index: np.ndarray,
) -> None:
    """One control tick for every arm. Updates ``e_max``, ``phase``, ``tau`` (also the
    previous torque for the rate clamp), ``error``, ``wrench`` in place and writes the
    torques into ``ctrl[ctrl_index]`` (pass an empty ``ctrl_index`` row count to skip)."""
    n_arms = site_index.shape[0]
    J = np.empty((6, ARM_DOF))
    JJt = np.empty((6, 6))
    v = np.empty(6)
    w = np.empty(6)
    y = np.empty(6)
    Jtn = np.empty(6)
    tn = np.empty(ARM_DOF)
    R = np.empty((3, 3))
    rot_err = np.empty(3)
    for a in range(n_arms):
        s = site_index[a]
        for r in range(6):
            for c in range(ARM_DOF):
                J[r, c] = jacobian[a, r, dof_index[a, c]]
        for r in range(3):
            for c in range(3):
                R[r, c] = site_mat[s, 3 * r + c]
        for i in range(3):
            error[a, i] = x_d[a, i] - site_pos[s, i]
        orientation_error_into(R_d[a], R, rot_err)
        for i in range(3):
            error[a, 3 + i] = rot_err[i]
        # Task-space velocity xdot = J qdot.
        for r in range(6):
            acc = 0.0
            for c in range(ARM_DOF):
                acc += J[r, c] * qvel[dof_index[a, c]]
            v[r] = acc
        # Per-axis wrench law, then damping on the tool velocity (seed eq. 4: -D xdot).
        for i in range(6):
            e = error[a, i]
            if law == LAW_CONSTANT:
                f = k_zeta[i] * e
                phase[a, i] = DIVERGENCE
            else:
                f, e_max[a, i], phase[a, i] = fic_axis_update(
                    e,
                    twist_d[a, i] - v[i],
                    e_max[a, i],
                    phase[a, i],
                    k_zeta[i],
                    x_b[i],
                    f_max[i],
                    beta[i],
                    error_deadband[i],
                    rate_deadband[i],
                    continuous,
                )
            w[i] = f - damping[i] * v[i]
            wrench[a, i] = w[i]
        # Null-space posture torque, projected with I - J^T (J J^T)^-1 J.
        for c in range(ARM_DOF):
            tn[c] = null_kp * (posture[a, c] - qpos[qpos_index[a, c]]) - null_kd * qvel[dof_index[a, c]]
        for r in range(6):
            acc = 0.0
            for c in range(ARM_DOF):
                acc += J[r, c] * tn[c]
            Jtn[r] = acc
            for r2 in range(6):
                acc2 = 0.0
                for c in range(ARM_DOF):
                    acc2 += J[r, c] * J[r2, c]
                JJt[r, r2] = acc2
            JJt[r, r] += JJT_REGULARISATION
        _solve_spd_6(JJt, Jtn, y)
        for c in range(ARM_DOF):
            acc = bias[dof_index[a, c]] + tn[c]
            for r in range(6):
                acc += J[r, c] * (w[r] - y[r])
            # Torque-rate clamp against the previous command, then the joint torque clamp.
            prev = tau[a, c]
            acc = min(max(acc, prev - max_torque_step), prev + max_torque_step)
            acc = min(max(acc, -torque_limit[c]), torque_limit[c])
            tau[a, c] = acc
        for c in range(ctrl_index.shape[1]):
            ctrl[ctrl_index[a, c]] = tau[a, c]


class TaskSpaceImpedanceController:
    """Common structure of FIC and IC for ``n_arms`` arms at a fixed tick ``dt`` (s).

    Subclasses pick the per-axis law. ``compute`` reads a :class:`RobotState` and a
    :class:`TaskReference` and returns the joint torques (n_arms, 7), N m; pass ``ctrl`` and
    ``ctrl_index`` to also write them straight into an actuator buffer (MuJoCo's
    ``data.ctrl``) without a Python-level copy.
    """

    name: str = ""
    _law: int = LAW_CONSTANT

    def __init__(self, params: ControllerParams | None = None, n_arms: int = 1, dt: float = 0.001) -> None:
        params = ControllerParams() if params is None else params
        if not isinstance(params, ControllerParams):
            raise TypeError(f"params must be a ControllerParams, got {type(params).__name__}")
        if n_arms < 1:
            raise ValueError(f"n_arms must be >= 1, got {n_arms}")
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a positive time step in seconds, got {dt}")
        self.params = params
        self.n_arms = n_arms
        self.dt = dt
        self._axis = params.gains.axis_arrays()
        self._continuous = params.gains.convergence == "continuous"
        self._posture = np.tile(np.array(params.null_space.posture, dtype=np.float64), (n_arms, 1))
        self._torque_limit = np.array(params.limits.torque, dtype=np.float64)
        self._max_torque_step = params.limits.rate * dt
        self.e_max = np.zeros((n_arms, 6))
        self.phase = np.full((n_arms, 6), DIVERGENCE, dtype=np.int64)
        self.torque = np.zeros((n_arms, ARM_DOF))
        self.error = np.zeros((n_arms, 6))
        self.wrench = np.zeros((n_arms, 6))
        self._no_ctrl = np.zeros(1)
        self._no_ctrl_index = np.zeros((n_arms, 0), dtype=np.int64)

    def reset(self, initial_torque: np.ndarray) -> None:
        """Clear the law's state; the rate clamp starts from ``initial_torque`` (n_arms, 7)."""
        initial_torque = np.asarray(initial_torque, dtype=np.float64)
        if initial_torque.shape != (self.n_arms, ARM_DOF):
            raise ValueError(f"initial_torque must have shape {(self.n_arms, ARM_DOF)}, got {initial_torque.shape}")
        self.e_max[:] = 0.0
        self.phase[:] = DIVERGENCE
        self.torque[:] = initial_torque
        self.error[:] = 0.0
        self.wrench[:] = 0.0

    def compute(
        self,
        state: RobotState,
        reference: TaskReference,
        ctrl: np.ndarray | None = None,
        ctrl_index: np.ndarray | None = None,
    ) -> np.ndarray:
        """Joint torques (n_arms, 7), N m, for one tick; the returned array is internal state."""
        axis = self._axis
        task_space_torque_kernel(
            self._law,
            self._continuous,
            state.qpos,
            state.qvel,
            state.bias,
            state.site_pos,
            state.site_mat,
            state.jacobian,
            state.qpos_index,
            state.dof_index,
            state.site_index,
            reference.position,
            reference.rotation,
            reference.twist,
            axis["k_zeta"],
            axis["x_b"],
            axis["f_max"],
            axis["beta"],
            axis["damping"],
            axis["error_deadband"],
            axis["rate_deadband"],
            self._posture,
            self.params.null_space.kp,
            self.params.null_space.kd,
            self._torque_limit,
            self._max_torque_step,
            self.e_max,
            self.phase,
            self.torque,
            self.error,
            self.wrench,
            self._no_ctrl if ctrl is None else ctrl,
            self._no_ctrl_index if ctrl_index is None else ctrl_index,
        )
        return self.torque


class FractalImpedanceController(TaskSpaceImpedanceController):
    """Fractal Impedance Control: per-axis divergence/convergence stiffness (seed eq. 1-4)."""

    name = "fic"
    _law = LAW_FIC


class ImpedanceController(TaskSpaceImpedanceController):
    """Classic impedance control with the constant stiffness K_zeta (seed eq. 10)."""

    name = "ic"
    _law = LAW_CONSTANT


CONTROLLERS: dict[str, type[TaskSpaceImpedanceController]] = {
    FractalImpedanceController.name: FractalImpedanceController,
    ImpedanceController.name: ImpedanceController,
}


def make_controller(
    name: str, params: ControllerParams | None = None, n_arms: int = 1, dt: float = 0.001
) -> TaskSpaceImpedanceController:
    """Build a controller by name ("fic" or "ic")."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; choose one of {sorted(CONTROLLERS)}")
    return CONTROLLERS[name](params, n_arms=n_arms, dt=dt)
