"""Operational-space control (Khatib 1987), the pose controller robosuite uses by default.

Per arm and tick, with the tool Jacobian ``J`` (6 x 7), the joint-space mass matrix ``M``
and the task-space inertia ``Lambda = (J M^-1 J^T)^+`` at the current configuration::

    F   = Lambda_task (k_p e - k_d u) + F_ff          (osc_robosuite)
    F   = K e - Lambda k_d u + F_ff                   (osc, compliance-matched)
    tau = J^T F + N^T tau_null + F_ND,        N^T = I - J^T Lambda J M^-1

``e = (x_d - x, log(R_d R^T))`` (world frame), ``u`` the tool twist (or its twist relative
to the set-point's, ``TaskSpaceGains(damping_on="velocity_error")``, as the impedance
controllers take it), ``F_ND`` the nonlinear effects. With the stiffness inside
``Lambda`` each axis behaves as a unit-mass spring-damper, ``e'' + k_d e' + k_p e = 0``:
the inertia shaping is what distinguishes OSC from impedance control, whose response
depends on the arm's configuration-dependent apparent mass. The torque-rate and torque
clamps are the impedance controllers'.

The inverse. ``Lambda`` is the pseudo-inverse of ``A = J M^-1 J^T`` from its
eigen-decomposition, dropping the directions whose eigenvalue is below ``LAMBDA_RCOND``
times the largest (robosuite takes ``numpy.linalg.pinv(A)``; Isaac Lab's OSC drops singular
values below 0.05). The same ``Lambda`` projects the posture torque, so ``J M^-1 N^T =
(I - A Lambda) J M^-1`` is zero to round-off wherever no direction is dropped: the posture
task never accelerates the tool, and on frictionless joints the error settles to zero. A
regularised ``(A + r I)^-1`` does not have this property: it leaks ``r Lambda_r J M^-1``
of the posture torque into the task, ``k_p e = -r z`` at rest (``z`` the posture torque's
task share), 1.5 mm with the earlier ``r = 1e-4``.

Two gain settings, both critically damped:

- ``controller="osc"``, compliance-matched to the IC: the stiffness is the IC's ``K_zeta``
  itself, outside ``Lambda``, so at rest ``K e = -f_ext`` and the static compliance is the
  IC's on every axis and at every posture, with no coupling between axes (100 N/m, 5 N
  m/rad with the authors' gains). Weighting a diagonal ``k_p`` by ``Lambda`` instead
  matches only the diagonal: ``Lambda K_p`` is a full matrix, and a 1 N push along x
  then also moved the tool 8.7 mm in z and tilted it 2.3 deg (at 10 N: 159 mm and 20
  deg). What stays operational-space is the damping, ``Lambda k_d u``: a
  decoupled, inertia-shaped damping, ``k_d,i = 2 sqrt(K_zeta,i (A(q0))_ii)``, critical
  for each axis's apparent mass ``1/(A(q0))_ii`` with the other axes free at the
  null-space posture ``q0`` (pinocchio, per tool). The null-space posture torque is the
  impedance controllers' ``50 (q0 - q) - 5 qdot``. The rotational stiffness acts on the
  rotation vector's components as the IC's does (isotropic with the authors' gains, where
  the SO(3) map of :mod:`controllers.impedance` changes nothing).
- ``controller="osc_robosuite"``, what a robosuite 1.5 user gets from ``OSC_POSE``'s
  defaults (its ``osc_pose.json`` and ``control_utils``): ``k_p = 150`` 1/s^2 on every
  axis, ``k_d = 2 sqrt(k_p)``, separate position and orientation inertias
  (``uncouple_pos_ori``: ``F`` from ``blockdiag(A_pp^+, A_oo^+)``; the projector keeps the
  coupled ``Lambda``), and the null-space torque ``M (10 (q0 - q) - 2 sqrt(10) qdot)``.

A commanded impedance (``action_mode="via_point_impedance"``) scales each axis's default
``k_p`` (``osc``: the stiffness itself, N/m and N m/rad) by the commanded stiffness over
``K_zeta``, and sets ``k_d`` critical for it times the commanded damping ratio.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from controllers.compiled import kernel
from controllers.fic import DIVERGENCE
from controllers.impedance import (
    SCALAR_DAMP_VELOCITY_ERROR,
    SCALAR_MAX_TORQUE_STEP,
    SCALAR_NULL_KD,
    SCALAR_NULL_KP,
    STATE_ERROR,
    STATE_PHASE,
    STATE_WRENCH,
    TaskSpaceImpedanceController,
    arm_jacobian_error_and_twist,
    critical_rate_matrix,
    damped_velocity,
    jacobian_product,
    posture_inverse_inertia,
    posture_torque,
    reference_side_effort,
    write_arm_torque,
)
from controllers.kernel_call import KernelCall
from controllers.linalg import cholesky_in_place, cholesky_solve, tracked_thresholded_inverse
from controllers.params import ControllerParams
from controllers.state import ARM_DOF, REF_WRENCH, RobotState, TaskReference

OSC_DAMPING_RATIO = 1.0  # robosuite's default; the damping ratio of ic_critical
# Eigenvalues of J M^-1 J^T below this share of the largest are dropped from Lambda.
# J M^-1 J^T spans 0.08-200 (1/kg, 1/(kg m^2)) at the Panda's home posture (condition
# number 2500), so 1e-6 drops nothing there, and caps the apparent mass felt along the
# stiffest direction near 5e3 kg as the arm approaches a singular posture.
LAMBDA_RCOND = 1e-6
# robosuite 1.5 OSC_POSE defaults (robosuite/controllers/config/default/parts/osc_pose.json;
# the null-space gains are robosuite.utils.control_utils.nullspace_torques's).
ROBOSUITE_KP = 150.0  # 1/s^2, every axis
ROBOSUITE_NULL_KP = 10.0  # 1/s^2, times M
ROBOSUITE_NULL_KD = 2.0 * math.sqrt(ROBOSUITE_NULL_KP)  # 1/s, times M
# Rows of the per-arm gain array (n_arms, N_GAIN_ROWS, 6): k_p, then the 6 x 6 damping
# gain matrix k_d (1/s), row by row.
GAIN_KP, GAIN_KD, N_GAIN_ROWS = 0, 1, 7
# Entries of the OSC's option array (N_OPTIONS,): separate position and orientation
# inertias (0/1), null-space torque times M (0/1), LAMBDA_RCOND, the stiffness outside
# Lambda (0/1: k_p in N/m and N m/rad, applied as K e).
OPTION_UNCOUPLED, OPTION_NULL_MASS_WEIGHTED, OPTION_RCOND, OPTION_UNWEIGHTED_STIFFNESS, N_OPTIONS = range(5)
# Rows of the kernel's scratch (N_OSC_WORK_ROWS, 7): the first row of each matrix block
# (J 6 x 7, the mass matrix's factor L 7 x 7, M^-1 J^T 7 x 6, the 6 x 6 blocks, the 3 x 3
# blocks), then one row per vector.
OSC_J, OSC_L, OSC_MINV_JT, OSC_A, OSC_ROTATED, OSC_SCRATCH, OSC_LAMBDA, OSC_LAMBDA_TASK = 0, 6, 13, 20, 26, 32, 38, 44
OSC_BLOCK, OSC_BLOCK_V, OSC_BLOCK_INV, OSC_BLOCK_B, OSC_R, OSC_R_D = 50, 53, 56, 59, 62, 65
(
    OSC_COLUMN, OSC_SOLVED, OSC_TN, OSC_V, OSC_U, OSC_ACCEL, OSC_F, OSC_JY, OSC_PROJECTED, OSC_ROT_ERR, OSC_COUPLING,
    N_OSC_WORK_ROWS,
) = range(68, 80)  # fmt: skip
# The eigenbases each arm's inverses start from (n_arms, N_BASES, 6, 6; the 3 x 3 blocks'
# in the top-left corner), the last tick's (linalg.tracked_thresholded_inverse).
BASIS_FULL, BASIS_POSITION, BASIS_ORIENTATION, N_BASES = range(4)


@kernel
def operational_space_torque_kernel(
    qpos: np.ndarray, qvel: np.ndarray, bias: np.ndarray, site_pos: np.ndarray, site_mat: np.ndarray, jacobian: np.ndarray,
    mass: np.ndarray, index: np.ndarray, reference: np.ndarray, scalars: np.ndarray, joint: np.ndarray, gains: np.ndarray,
    options: np.ndarray, axis_state: np.ndarray, tau: np.ndarray, ctrl: np.ndarray, ctrl_index: np.ndarray, work: np.ndarray,
    eigenbasis: np.ndarray,
) -> None:  # fmt: skip
    """One control tick for every arm; the arguments are those of
    :func:`controllers.impedance.task_space_torque_kernel`, plus ``mass`` (n, 7, 7, kg m^2),
    ``gains`` (n, N_GAIN_ROWS, 6: k_p in 1/s^2, k_d in 1/s) instead of the damping, and
    ``options`` (N_OPTIONS,, entries ``OPTION_*``) and ``work`` (N_OSC_WORK_ROWS, 7), the
    scratch (rows ``OSC_*``: the tick allocates nothing), and ``eigenbasis`` (n, N_BASES, 6, 6),
    where each inverse of ``J M^-1 J^T`` (or of its blocks) starts from the last tick's
    eigenvectors; updated."""
    null_kp = scalars[SCALAR_NULL_KP]
    null_kd = scalars[SCALAR_NULL_KD]
    max_step = scalars[SCALAR_MAX_TORQUE_STEP]
    velocity_error = scalars[SCALAR_DAMP_VELOCITY_ERROR] != 0.0
    uncoupled = options[OPTION_UNCOUPLED] != 0.0
    mass_weighted = options[OPTION_NULL_MASS_WEIGHTED] != 0.0
    rcond = options[OPTION_RCOND]
    unweighted_stiffness = options[OPTION_UNWEIGHTED_STIFFNESS] != 0.0
    J, L, Minv_Jt = work[OSC_J : OSC_J + 6], work[OSC_L : OSC_L + ARM_DOF], work[OSC_MINV_JT : OSC_MINV_JT + ARM_DOF, :6]
    A, rotated, scratch = work[OSC_A : OSC_A + 6, :6], work[OSC_ROTATED : OSC_ROTATED + 6, :6], work[OSC_SCRATCH : OSC_SCRATCH + 6, :6]
    lam, lam_task = work[OSC_LAMBDA : OSC_LAMBDA + 6, :6], work[OSC_LAMBDA_TASK : OSC_LAMBDA_TASK + 6, :6]
    block, block_v = work[OSC_BLOCK : OSC_BLOCK + 3, :3], work[OSC_BLOCK_V : OSC_BLOCK_V + 3, :3]
    block_inv, block_b = work[OSC_BLOCK_INV : OSC_BLOCK_INV + 3, :3], work[OSC_BLOCK_B : OSC_BLOCK_B + 3, :3]
    R, R_d = work[OSC_R : OSC_R + 3, :3], work[OSC_R_D : OSC_R_D + 3, :3]
    column, solved, tn = work[OSC_COLUMN], work[OSC_SOLVED], work[OSC_TN]
    v, u, accel, F = work[OSC_V, :6], work[OSC_U, :6], work[OSC_ACCEL, :6], work[OSC_F, :6]
    Jy, projected, rot_err, coupling = work[OSC_JY, :6], work[OSC_PROJECTED, :6], work[OSC_ROT_ERR, :3], work[OSC_COUPLING, :6]
    for a in range(index.shape[0]):
        arm_jacobian_error_and_twist(a, jacobian, site_pos, site_mat, qvel, index, reference, axis_state, J, v, R, R_d, rot_err)
        for r in range(ARM_DOF):
            for c in range(ARM_DOF):
                L[r, c] = mass[a, r, c]
        cholesky_in_place(L, ARM_DOF)
        # M^-1 J^T, column by column, then A = J M^-1 J^T and Lambda = A^+.
        for k in range(6):
            for c in range(ARM_DOF):
                column[c] = J[k, c]
            cholesky_solve(L, column, solved, ARM_DOF)
            for c in range(ARM_DOF):
                Minv_Jt[c, k] = solved[c]
        for r in range(6):
            for k in range(6):
                acc = 0.0
                for c in range(ARM_DOF):
                    acc += J[r, c] * Minv_Jt[c, k]
                A[r, k] = acc
        tracked_thresholded_inverse(A, eigenbasis[a, BASIS_FULL], rotated, scratch, lam, 6, rcond)
        if uncoupled:  # blockdiag((J_p M^-1 J_p^T)^+, (J_o M^-1 J_o^T)^+)
            for r in range(6):
                for k in range(6):
                    lam_task[r, k] = 0.0
            for start, basis in ((0, BASIS_POSITION), (3, BASIS_ORIENTATION)):
                for r in range(3):
                    for k in range(3):
                        block[r, k] = A[start + r, start + k]
                tracked_thresholded_inverse(block, eigenbasis[a, basis, :3, :3], block_b, block_v, block_inv, 3, rcond)
                for r in range(3):
                    for k in range(3):
                        lam_task[start + r, start + k] = block_inv[r, k]
        else:
            for r in range(6):
                for k in range(6):
                    lam_task[r, k] = lam[r, k]
        damped_velocity(a, reference, v, R, R_d, velocity_error, u)
        for i in range(6):
            accel[i] = gains[a, GAIN_KP, i] * axis_state[a, STATE_ERROR, i]
        for r in range(6):
            spring, damping = 0.0, 0.0
            for k in range(6):
                spring += lam_task[r, k] * accel[k]
                damped = 0.0
                for j in range(6):
                    damped += gains[a, GAIN_KD + k, j] * u[j]
                damping -= lam_task[r, k] * damped
            if unweighted_stiffness:
                spring = accel[r]
            F[r] = reference[a, REF_WRENCH + r] + spring + damping
            coupling[r] = spring + damping if velocity_error else spring
            axis_state[a, STATE_WRENCH, r] = F[r]
            axis_state[a, STATE_PHASE, r] = DIVERGENCE
        reference_side_effort(a, coupling, R, R_d, axis_state)
        # Null-space posture torque (times M for robosuite's), projected with
        # N^T = I - J^T Lambda J M^-1.
        posture_torque(a, qpos, qvel, index, joint, null_kp, null_kd, tn)
        if mass_weighted:
            for c in range(ARM_DOF):
                column[c] = tn[c]
            for r in range(ARM_DOF):
                acc = 0.0
                for c in range(ARM_DOF):
                    acc += mass[a, r, c] * column[c]
                tn[r] = acc
        cholesky_solve(L, tn, solved, ARM_DOF)
        jacobian_product(J, solved, Jy)
        for r in range(6):
            acc = 0.0
            for k in range(6):
                acc += lam[r, k] * Jy[k]
            projected[r] = acc
        write_arm_torque(a, J, F, projected, tn, bias, index, max_step, joint, tau, ctrl, ctrl_index)


def critically_damped_gains(kp: np.ndarray, damping_ratio: np.ndarray | float, mobility: np.ndarray | None = None) -> np.ndarray:
    """(n_arms, N_GAIN_ROWS, 6) gains from ``kp`` (n_arms, 6) and a damping ratio (one, or
    one per axis).

    Without ``mobility``, ``k_p`` is an acceleration gain (1/s^2, inside ``Lambda``) and
    ``k_d = 2 zeta sqrt(k_p)`` per axis. With ``mobility``, ``J M^-1 J^T`` at the posture
    (n_arms, 6, 6), ``k_p`` is a stiffness ``K`` (N/m, N m/rad) applied outside ``Lambda``;
    the closed loop is then ``e'' + k_d e' + A K e = 0``, whose modes mix the axes, and
    ``k_d = 2 Z sqrt(A K)`` (``Z = diag(zeta)``;
    :func:`controllers.impedance.critical_rate_matrix`) damps each mode critically at
    ``zeta = 1``; a diagonal ``k_d`` would overdamp the slow ones (a 4 s time constant
    against 0.5 s here)."""
    zeta = np.broadcast_to(np.asarray(damping_ratio, dtype=np.float64), (6,))
    if not (np.all(np.isfinite(zeta)) and np.all(zeta > 0.0)):
        raise ValueError(f"damping_ratio must be finite and > 0, got {damping_ratio}")
    gains = np.zeros((kp.shape[0], N_GAIN_ROWS, 6))
    gains[:, GAIN_KP] = kp
    for arm, k in enumerate(kp):
        rate = np.diag(np.sqrt(k)) if mobility is None else critical_rate_matrix(mobility[arm], k)
        gains[arm, GAIN_KD : GAIN_KD + 6] = 2.0 * zeta[:, None] * rate
    return gains


class OperationalSpaceController(TaskSpaceImpedanceController):
    """Operational-space control compliance-matched to the IC: the IC's stiffness outside
    ``Lambda`` and an inertia-shaped critical damping (see the module docstring); needs the
    arms' tools for its damping. ``damping`` is not used (the damping is ``k_d``, per arm
    and axis)."""

    name = "osc"
    reads_mass_matrix = True
    uncouple_position_orientation = False
    null_space_mass_weighted = False
    stiffness_weighted_by_inertia = False

    def __init__(
        self, params: ControllerParams | None = None, n_arms: int = 1, dt: float = 0.001, tools: Sequence[str] | None = None
    ) -> None:
        if tools is None or len(tools) != n_arms:
            raise ValueError(f"controller {self.name!r} needs the tool of each of the {n_arms} arm(s) to compute its gains")
        params = ControllerParams() if params is None else params
        self._stiffness = np.array([axis.k_zeta for axis in params.gains.axes])
        mobility = posture_inverse_inertia(params, tools)
        self._damping_mobility = None if self.stiffness_weighted_by_inertia else mobility
        self._default_kp = self.default_kp(n_arms)
        self._default_gains = critically_damped_gains(self._default_kp, OSC_DAMPING_RATIO, self._damping_mobility)
        self.gains = self._default_gains.copy()
        self._options = np.zeros(N_OPTIONS)
        self._options[OPTION_UNCOUPLED] = 1.0 if self.uncouple_position_orientation else 0.0
        self._options[OPTION_NULL_MASS_WEIGHTED] = 1.0 if self.null_space_mass_weighted else 0.0
        self._options[OPTION_RCOND] = LAMBDA_RCOND
        self._options[OPTION_UNWEIGHTED_STIFFNESS] = 0.0 if self.stiffness_weighted_by_inertia else 1.0
        self._osc_work = np.zeros((N_OSC_WORK_ROWS, ARM_DOF))  # the kernel's scratch
        self._eigenbasis = np.zeros((n_arms, N_BASES, 6, 6))  # set by reset()
        super().__init__(params, n_arms=n_arms, dt=dt, tools=tools)

    def default_kp(self, n_arms: int) -> np.ndarray:
        """(n_arms, 6) the setting's ``k_p``: the IC's stiffness here (N/m, N m/rad)."""
        return np.tile(self._stiffness, (n_arms, 1))

    def _apply_impedance(self, arm: int, stiffness: np.ndarray, damping_ratio: np.ndarray) -> None:
        """Each axis's default ``k_p`` times the commanded stiffness over ``K_zeta``, and
        ``k_d`` critical for it times the commanded damping ratio."""
        super()._apply_impedance(arm, stiffness, damping_ratio)  # K_zeta and D too: read by info
        kp = self._default_kp[arm] * stiffness / self._stiffness
        mobility = None if self._damping_mobility is None else self._damping_mobility[arm : arm + 1]
        self.gains[arm] = critically_damped_gains(kp[None, :], damping_ratio, mobility)[0]

    def restore_impedance(self) -> None:
        super().restore_impedance()
        self.gains[:] = self._default_gains

    def reset(self, initial_torque: np.ndarray) -> None:
        super().reset(initial_torque)
        self._eigenbasis[:] = np.eye(6)  # no last tick: the first inverses start cold

    def tick_call(
        self, state: RobotState, reference: TaskReference, ctrl: np.ndarray | None = None, ctrl_index: np.ndarray | None = None
    ) -> KernelCall:
        ctrl = self._no_ctrl if ctrl is None else ctrl
        ctrl_index = self._no_ctrl_index if ctrl_index is None else ctrl_index
        self._check_inputs(state, reference, ctrl, ctrl_index)
        arguments = (
            state.qpos, state.qvel, state.bias, state.site_pos, state.site_mat, state.jacobian, state.mass, state.packed_index,
            reference.packed, self._scalars, self._joint, self.gains, self._options, self._axis_state, self.torque, ctrl,
            ctrl_index, self._osc_work, self._eigenbasis,
        )  # fmt: skip
        return KernelCall(operational_space_torque_kernel, arguments)


class RobosuiteOperationalSpaceController(OperationalSpaceController):
    """Operational-space pose control as robosuite 1.5's ``OSC_POSE`` defaults configure
    it: ``k_p = 150`` 1/s^2 per axis, critically damped, separate position and orientation
    inertias, null-space torque ``M (10 (q0 - q) - 2 sqrt(10) qdot)`` (module docstring)."""

    name = "osc_robosuite"
    uncouple_position_orientation = True
    null_space_mass_weighted = True
    stiffness_weighted_by_inertia = True

    def __init__(
        self, params: ControllerParams | None = None, n_arms: int = 1, dt: float = 0.001, tools: Sequence[str] | None = None
    ) -> None:
        super().__init__(params, n_arms=n_arms, dt=dt, tools=tools)
        self._scalars[SCALAR_NULL_KP] = ROBOSUITE_NULL_KP
        self._scalars[SCALAR_NULL_KD] = ROBOSUITE_NULL_KD

    def default_kp(self, n_arms: int) -> np.ndarray:
        """(n_arms, 6) robosuite's 150 1/s^2 on every axis."""
        return np.full((n_arms, 6), ROBOSUITE_KP)
