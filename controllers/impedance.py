"""Task-space interaction controllers: FIC (paper eq. 4), classic IC (paper eq. 10) and
the energy-tank VIC (:mod:`controllers.energy_tank`).

They share one structure and one compiled kernel::

    tau = J^T (G(e) F(e) - D u + F_ff) + F_ND + (I - J^T (J J^T)^-1 J) tau_null
    tau_null = kp (q0 - q) - kd qdot

with ``e = (x_d - x, log(R_d R^T))`` in the world frame, ``F_ND`` the nonlinear effects
(gravity + Coriolis), then a torque-rate clamp (N m/s, applied per tick) and a joint
torque clamp. ``F_ff`` is the reference's feed-forward wrench (zero unless a task sets
it, e.g. the paper's eq. 7 virtual force from the haptic master). The damping acts on
``u = xdot`` (the paper's eq. 4, the default) or on the twist relative to the set-point's,
``u = (xdot - xdot_d, omega - E^T omega_d)`` with ``E = R_d R^T``
(``TaskSpaceGains(damping_on="velocity_error")``): the rotational part is the rate the law
itself reads (below), so a tool that turns with its set-point at a constant offset is not
damped, as a tool that moves with it at a constant offset is not. The controllers differ
only in the per-axis law ``F(e)``: constant stiffness ``K_zeta e`` for IC, the stateful
fractal law of :mod:`controllers.fic` for FIC, and for the VIC ``K_zeta e`` plus a
variable part that the arm's energy tank pays for.

Rotation on SO(3). The per-axis law acts on the components of the rotation vector ``e_r
= log(R_d R^T)``, which are coordinates on SO(3), not independent joints: a torque equal
to the per-axis force ``F_r(e_r)`` is not a gradient on SO(3) unless the law is isotropic,
and slow closed rotation loops then do net work on the robot. ``G`` maps the rotational
part through the inverse right Jacobian of SO(3), ``tau_r = J_r(e_r)^-T F_r``, the torque
whose power equals ``-F_r . de_r/dt`` (Bullo and Murray 1999; Stramigioli 2001, on
geometric springs). With ``E = R_d R^T``, ``J_r(e_r) de_r/dt = E^T omega_d - omega``, so
the work the per-axis law does along any error path in rotation-vector coordinates is
exactly the work the torque does on the robot: every passivity property of the scalar
law (:mod:`controllers.fic`) holds on SO(3). The law also reads that true rate
``de_r/dt`` for its phases. For an isotropic law (the IC with the authors' gains)
``J_r^-T e_r = e_r``: nothing changes.

The effort bound on SO(3). ``J_r^-T`` keeps a component along the error axis and
stretches the part across it by ``(theta/2)/sin(theta/2)`` (``theta = |e_r|``): 1.03x at
``x_b`` = 0.785 rad, 1.37x at 1.5 rad, 2.4x near pi. The FIC's promise is an effort of at
most ``F_max`` per axis, so its mapped torque is scaled back to that bound when it passes
it, by one factor ``s <= 1`` (the direction is kept). A scaled torque no longer does the
work the law's energy account books, ``s F_r . de_r/dt`` instead of ``F_r . de_r/dt``:
while it takes in less than the account books (the error growing), the difference is a
deficit, and the torque gives back nothing until the law's own returns have paid it
(:func:`bound_rotational_torque`). The bounded torque's net work on the robot is then at
most the law's along any path, so the law's passivity holds with the bound, and ``|tau_i|
<= F_max,i`` at every error up to pi. Translation needs none of this: each axis is its
own coordinate, and its force is bounded by the law.

The kernel loops over arms; each arm has its own state and reads only its own rows, so
two arms are two independent controllers that happen to run in one call.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from controllers.compiled import kernel
from controllers.energy_tank import (
    N_TANK_PARAMS,
    N_TANK_ROWS,
    TANK_BOUND,
    TANK_DISSIPATED_POWER,
    TANK_DT,
    TANK_ENERGY,
    TANK_FLOOR,
    TANK_SCALE,
    TANK_VARIABLE_POWER,
    scheduled_variable_force,
    tank_step,
)
from controllers.fic import AXIS_BETA, AXIS_F_MAX, AXIS_K_ZETA, AXIS_X_B, DIVERGENCE, N_AXIS_ROWS, fic_packed_axis_update
from controllers.kernel_call import KernelCall
from controllers.linalg import cholesky_in_place, cholesky_solve
from controllers.params import ControllerParams
from controllers.so3 import inverse_right_jacobian_apply, orientation_error_into
from controllers.state import (
    ARM_DOF,
    INDEX_DOF,
    INDEX_QPOS,
    INDEX_SITE,
    REF_POSITION,
    REF_ROTATION,
    REF_TWIST,
    REF_WRENCH,
    REFERENCE_SIZE,
    RobotState,
    TaskReference,
)

LAW_CONSTANT = 0
LAW_FIC = 1
LAW_VIC_TANK = 2
# Tikhonov term on J J^T (m^2): keeps the projector defined at a kinematic singularity.
JJT_REGULARISATION = 1e-8


@kernel
def _solve_spd_6(A: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """Solve A out = b for a symmetric positive-definite 6x6 A (Cholesky, in place on A)."""
    cholesky_in_place(A, 6)
    cholesky_solve(A, b, out, 6)


# Rows of the per-axis state (n_arms, N_STATE_ROWS, 6).
STATE_E_MAX, STATE_PHASE, STATE_ERROR, STATE_WRENCH, STATE_COUPLING, N_STATE_ROWS = range(6)
# Entries of the packed scalar array.
(
    SCALAR_LAW, SCALAR_CONTINUOUS, SCALAR_NULL_KP, SCALAR_NULL_KD, SCALAR_MAX_TORQUE_STEP, SCALAR_PASSIVE,
    SCALAR_DAMP_VELOCITY_ERROR, SCALAR_DT, N_SCALARS,
) = range(9)  # fmt: skip
# Columns of the FIC's rotational bound account (n_arms, N_BOUND_ROWS)
# (:func:`bound_rotational_torque`): the energy the law's account credits that the bounded
# torque has not exchanged with the robot (J), and the last tick's scale of the torque.
BOUND_DEFICIT, BOUND_SCALE, N_BOUND_ROWS = range(3)
# Rows of the per-arm joint array (n_arms, N_JOINT_ROWS, 7).
JOINT_POSTURE, JOINT_TORQUE_LIMIT, N_JOINT_ROWS = range(3)
# Rows of the tick's scratch (N_WORK_ROWS, 7): blocks for the arm's Jacobian J (6 rows), J J^T
# (6 rows of 6), R and R_d (3 rows of 3 each) and the SO(3) helpers' scratch (4 rows of 3),
# then one row per vector.
WORK_J, WORK_JJT, WORK_R, WORK_R_D, WORK_SO3 = 0, 6, 12, 15, 18
WORK_V, WORK_U, WORK_RATE, WORK_PORT, WORK_SPRING, WORK_W, WORK_Y, WORK_JTN, WORK_TN, WORK_ROT_ERR, WORK_VARIABLE = range(22, 33)
N_WORK_ROWS = 33


@kernel
def arm_jacobian_error_and_twist(
    a: int, jacobian: np.ndarray, site_pos: np.ndarray, site_mat: np.ndarray, qvel: np.ndarray, index: np.ndarray,
    reference: np.ndarray, axis_state: np.ndarray, J: np.ndarray, v: np.ndarray, R: np.ndarray, R_d: np.ndarray,
    rot_err: np.ndarray,
) -> None:  # fmt: skip
    """For arm ``a``: its tool Jacobian over its joints into ``J`` (6, 7), the pose error
    ``(x_d - x, log(R_d R^T))`` into ``axis_state[a, STATE_ERROR]`` (m, rad) and the tool
    twist ``J qdot`` into ``v`` (m/s, rad/s). ``R``, ``R_d`` (3, 3) and ``rot_err`` (3,)
    are the caller's scratch (allocated once per tick, not per arm)."""
    s = index[a, INDEX_SITE]
    for r in range(6):
        for c in range(ARM_DOF):
            J[r, c] = jacobian[a, r, index[a, INDEX_DOF + c]]
    for r in range(3):
        for c in range(3):
            R[r, c] = site_mat[s, 3 * r + c]
            R_d[r, c] = reference[a, REF_ROTATION + 3 * r + c]
    for i in range(3):
        axis_state[a, STATE_ERROR, i] = reference[a, REF_POSITION + i] - site_pos[s, i]
    orientation_error_into(R_d, R, rot_err)
    for i in range(3):
        axis_state[a, STATE_ERROR, 3 + i] = rot_err[i]
    for r in range(6):
        acc = 0.0
        for c in range(ARM_DOF):
            acc += J[r, c] * qvel[index[a, INDEX_DOF + c]]
        v[r] = acc


@kernel
def arm_error_rate(
    a: int, reference: np.ndarray, axis_state: np.ndarray, v: np.ndarray, R: np.ndarray, R_d: np.ndarray, rate: np.ndarray,
    scratch: np.ndarray,
) -> None:  # fmt: skip
    """Arm ``a``'s error rate ``de/dt`` into ``rate`` (6,): ``xdot_d - xdot`` on translation
    (m/s) and the rotation vector's rate ``J_r(e_r)^-1 (E^T omega_d - omega)`` on rotation
    (rad/s, ``E = R_d R^T``; module docstring), from the tool twist ``v`` and the
    orientations ``R``, ``R_d`` (3, 3) that :func:`arm_jacobian_error_and_twist` filled.
    ``scratch`` is the caller's (4, 3)."""
    e_r, omega_d_local, relative, rotation_rate = scratch[0], scratch[1], scratch[2], scratch[3]
    for i in range(3):
        rate[i] = reference[a, REF_TWIST + i] - v[i]
        e_r[i] = axis_state[a, STATE_ERROR, 3 + i]
    for i in range(3):  # R_d^T omega_d
        acc = 0.0
        for k in range(3):
            acc += R_d[k, i] * reference[a, REF_TWIST + 3 + k]
        omega_d_local[i] = acc
    for i in range(3):  # E^T omega_d - omega = R R_d^T omega_d - omega
        acc = 0.0
        for k in range(3):
            acc += R[i, k] * omega_d_local[k]
        relative[i] = acc - v[3 + i]
    inverse_right_jacobian_apply(e_r, relative, False, rotation_rate)
    for i in range(3):
        rate[3 + i] = rotation_rate[i]


@kernel
def map_rotational_law(a: int, axis_state: np.ndarray, spring: np.ndarray, scratch: np.ndarray) -> None:
    """Map the rotational part of arm ``a``'s per-axis law ``spring`` (6,) onto SO(3) in
    place: ``tau_r = J_r(e_r)^-T F_r`` (N m; module docstring). ``scratch`` is the
    caller's (4, 3)."""
    e_r, f_r, torque = scratch[0], scratch[1], scratch[2]
    for i in range(3):
        e_r[i] = axis_state[a, STATE_ERROR, 3 + i]
        f_r[i] = spring[3 + i]
    inverse_right_jacobian_apply(e_r, f_r, True, torque)
    for i in range(3):
        spring[3 + i] = torque[i]


@kernel
def damped_velocity(
    a: int, reference: np.ndarray, v: np.ndarray, R: np.ndarray, R_d: np.ndarray, velocity_error: bool, u: np.ndarray
) -> None:  # fmt: skip
    """The velocity arm ``a``'s damping acts on, into ``u`` (6,): the tool twist ``v``, or
    with ``velocity_error`` the twist relative to the set-point's, ``(xdot - xdot_d, omega
    - E^T omega_d)`` with ``E = R_d R^T`` (m/s, rad/s; ``R``, ``R_d`` (3, 3)). Its
    rotational part is ``-J_r(e_r) de_r/dt``, the law's own error rate as a twist
    (module docstring): zero for a tool that turns with its set-point at a constant offset,
    as the translational part is for a tool that moves with it."""
    if not velocity_error:
        for i in range(6):
            u[i] = v[i]
        return
    for i in range(3):
        u[i] = v[i] - reference[a, REF_TWIST + i]
    for i in range(3):  # omega - R R_d^T omega_d
        acc = 0.0
        for k in range(3):
            local = R_d[0, k] * reference[a, REF_TWIST + 3] + R_d[1, k] * reference[a, REF_TWIST + 4]
            local += R_d[2, k] * reference[a, REF_TWIST + 5]
            acc += R[i, k] * local
        u[3 + i] = v[3 + i] - acc


@kernel
def reference_side_effort(a: int, coupling: np.ndarray, R: np.ndarray, R_d: np.ndarray, axis_state: np.ndarray) -> None:
    """Arm ``a``'s effort on its set-point into ``axis_state[a, STATE_COUPLING]`` (N, N m;
    world frame): from ``coupling`` (6,), the part of the commanded wrench that couples the
    tool to the set-point (the stiffness, and the damping when it acts on the velocity
    error; not the feed-forward, not a damping on the tool's own velocity). The power the
    controller takes in from the set-point is this effort times the set-point's twist
    ``(xdot_d, omega_d)``: the translational part is ``coupling`` itself, the rotational
    part ``E coupling_r`` (``E = R_d R^T``), since the law sees the set-point's turn as
    ``E^T omega_d`` (module docstring)."""
    for i in range(3):
        axis_state[a, STATE_COUPLING, i] = coupling[i]
    for i in range(3):  # R_d R^T coupling_r
        acc = 0.0
        for k in range(3):
            acc += R_d[i, k] * (R[0, k] * coupling[3] + R[1, k] * coupling[4] + R[2, k] * coupling[5])
        axis_state[a, STATE_COUPLING, 3 + i] = acc


@kernel
def bound_rotational_torque(
    a: int, law_power: float, torque: np.ndarray, axis: np.ndarray, bound: np.ndarray, dt: float
) -> None:  # fmt: skip
    """Bound arm ``a``'s mapped rotational torque ``torque`` (3,), N m, in place to
    ``F_max`` per axis, keeping the controller passive (module docstring, "The effort
    bound on SO(3)").

    ``law_power`` (W) is the power the per-axis law's field takes in from the robot over
    this tick, ``F_r . de_r/dt`` (what its energy account books). The torque is scaled by
    ``s = min(1, min_i F_max,i / |tau_i|)``, which keeps its direction; the field then
    exchanges ``s law_power``, and ``bound[a, BOUND_DEFICIT]`` counts what the law's
    account has booked beyond that (J; negative: the torque has given the robot less than
    the account). While the deficit is positive, the torque gives back no energy until
    the law's returns have paid it: over any path from rest the bounded torque's net work
    on the robot is at most the law's."""
    scale = 1.0
    for i in range(3):
        limit = axis[AXIS_F_MAX, 3 + i]
        if abs(torque[i]) * scale > limit:
            scale = limit / abs(torque[i])
    deficit = bound[a, BOUND_DEFICIT]
    returned = -scale * law_power * dt  # energy the bounded torque would hand back this tick
    if returned > 0.0 and deficit > 0.0:
        scale *= max(0.0, 1.0 - deficit / returned)
    for i in range(3):
        torque[i] *= scale
    bound[a, BOUND_DEFICIT] = deficit + (1.0 - scale) * law_power * dt
    bound[a, BOUND_SCALE] = scale


@kernel
def posture_torque(
    a: int, qpos: np.ndarray, qvel: np.ndarray, index: np.ndarray, joint: np.ndarray, kp: float, kd: float, tn: np.ndarray
) -> None:
    """Arm ``a``'s null-space posture torque ``kp (q0 - q) - kd qdot`` into ``tn`` (7,), N m."""
    for c in range(ARM_DOF):
        tn[c] = kp * (joint[a, JOINT_POSTURE, c] - qpos[index[a, INDEX_QPOS + c]]) - kd * qvel[index[a, INDEX_DOF + c]]


@kernel
def apply_clamped_torque(a: int, c: int, torque: float, max_step: float, joint: np.ndarray, tau: np.ndarray) -> None:
    """``tau[a, c]`` = ``torque`` (N m) after the rate clamp against the previous command
    (``max_step`` per tick) and the joint's torque clamp."""
    prev = tau[a, c]
    torque = min(max(torque, prev - max_step), prev + max_step)
    limit = joint[a, JOINT_TORQUE_LIMIT, c]
    tau[a, c] = min(max(torque, -limit), limit)


@kernel
def jacobian_product(J: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """``out = J x``: the (6, 7) tool Jacobian on a joint-space vector (7,)."""
    for r in range(6):
        acc = 0.0
        for c in range(ARM_DOF):
            acc += J[r, c] * x[c]
        out[r] = acc


@kernel
def write_arm_torque(
    a: int, J: np.ndarray, wrench: np.ndarray, projected: np.ndarray, tn: np.ndarray, bias: np.ndarray, index: np.ndarray,
    max_step: float, joint: np.ndarray, tau: np.ndarray, ctrl: np.ndarray, ctrl_index: np.ndarray,
) -> None:  # fmt: skip
    """Arm ``a``'s joint torque ``F_ND + tau_null + J^T (wrench - projected)`` (N m),
    ``projected`` being the posture torque's task-space share, through the rate and torque
    clamps into ``tau[a]`` and ``ctrl[ctrl_index[a]]``."""
    for c in range(ARM_DOF):
        acc = bias[index[a, INDEX_DOF + c]] + tn[c]
        for r in range(6):
            acc += J[r, c] * (wrench[r] - projected[r])
        apply_clamped_torque(a, c, acc, max_step, joint, tau)
    for c in range(ctrl_index.shape[1]):
        ctrl[ctrl_index[a, c]] = tau[a, c]


@kernel
def task_space_torque_kernel(
    qpos: np.ndarray,
    qvel: np.ndarray,
    bias: np.ndarray,
    site_pos: np.ndarray,
    site_mat: np.ndarray,
    jacobian: np.ndarray,
    index: np.ndarray,
    reference: np.ndarray,
    axis: np.ndarray,
    scalars: np.ndarray,
    joint: np.ndarray,
    damping: np.ndarray,
    constant: np.ndarray,
    axis_state: np.ndarray,
    tank: np.ndarray,
    tank_params: np.ndarray,
    bound: np.ndarray,
    tau: np.ndarray,
    ctrl: np.ndarray,
    ctrl_index: np.ndarray,
    work: np.ndarray,
) -> None:
    """One control tick for every arm (arguments packed: numba's per-argument dispatch
    cost dominates a tick otherwise).

    Args:
        qpos, qvel, bias, site_pos, site_mat, jacobian: see :class:`RobotState`.
        index: (n, 15) per arm, columns ``INDEX_*``: qpos indices (7), dof indices (7),
            TCP site row (1).
        reference: (n, 24) per arm, columns ``REF_*``: x_d (3), R_d row-major (9), desired
            twist (6), feed-forward wrench (6).
        axis: (n, N_AXIS_ROWS, 6) per arm, the per-axis parameters, rows ``AXIS_*``
            (:meth:`controllers.params.TaskSpaceGains.packed_axes`).
        scalars: (N_SCALARS,) entries ``SCALAR_*``: law, continuous (0/1), null-space kp,
            kd, torque step per tick, passive FIC law (0/1), damping on the velocity error
            (0/1), the tick (s).
        joint: (n, N_JOINT_ROWS, 7) rows ``JOINT_*``: posture q0 and torque limit per arm.
        damping: (n, 6, 6) task-space damping matrix D per arm (N s/m, N m s/rad; diagonal
            but for the critically damped IC's).
        constant: (n, 6) the VIC's constant stiffness K_min per arm and axis (N/m, N m/rad).
        axis_state: (n, N_STATE_ROWS, 6) rows ``STATE_*``: e_max, phase, error, wrench and
            the effort on the set-point (:func:`reference_side_effort`) per arm; updated.
        tank, tank_params: the VIC's energy tanks (n, N_TANK_ROWS) and their parameters
            (:mod:`controllers.energy_tank`); read and updated by the VIC law only.
        bound: (n, N_BOUND_ROWS) the FIC's rotational bound account, columns ``BOUND_*``
            (:func:`bound_rotational_torque`); read and updated by the FIC law only.
        tau: (n, 7) previous torque on entry (for the rate clamp), new torque on exit.
        ctrl, ctrl_index: the torques are also written to ``ctrl[ctrl_index[a]]``
            (``ctrl_index`` with 0 columns skips this).
        work: (N_WORK_ROWS, 7) scratch, rows ``WORK_*`` (the tick allocates nothing).
    """
    law = int(scalars[SCALAR_LAW])
    continuous = scalars[SCALAR_CONTINUOUS] != 0.0
    passive = scalars[SCALAR_PASSIVE] != 0.0
    velocity_error = scalars[SCALAR_DAMP_VELOCITY_ERROR] != 0.0
    null_kp = scalars[SCALAR_NULL_KP]
    null_kd = scalars[SCALAR_NULL_KD]
    max_step = scalars[SCALAR_MAX_TORQUE_STEP]
    dt = scalars[SCALAR_DT]
    n_arms = index.shape[0]
    J = work[WORK_J : WORK_J + 6]
    JJt = work[WORK_JJT : WORK_JJT + 6, :6]
    R = work[WORK_R : WORK_R + 3, :3]
    R_d = work[WORK_R_D : WORK_R_D + 3, :3]
    so3_scratch = work[WORK_SO3 : WORK_SO3 + 4, :3]
    v, u, rate, port = work[WORK_V, :6], work[WORK_U, :6], work[WORK_RATE, :6], work[WORK_PORT, :6]
    spring, w, y, Jtn = work[WORK_SPRING, :6], work[WORK_W, :6], work[WORK_Y, :6], work[WORK_JTN, :6]
    tn, rot_err, variable = work[WORK_TN], work[WORK_ROT_ERR, :3], work[WORK_VARIABLE, :6]
    variable[:] = 0.0
    for a in range(n_arms):
        arm_jacobian_error_and_twist(a, jacobian, site_pos, site_mat, qvel, index, reference, axis_state, J, v, R, R_d, rot_err)
        if law != LAW_CONSTANT:  # the stateful laws' phases read the error's rate
            arm_error_rate(a, reference, axis_state, v, R, R_d, rate, so3_scratch)
        # Per-axis law on the error's coordinates.
        for i in range(6):
            e = axis_state[a, STATE_ERROR, i]
            if law == LAW_CONSTANT:
                f = axis[a, AXIS_K_ZETA, i] * e
                axis_state[a, STATE_PHASE, i] = DIVERGENCE
            else:
                e_max_held, phase_held = axis_state[a, STATE_E_MAX, i], int(axis_state[a, STATE_PHASE, i])
                if law == LAW_FIC:
                    f, e_max, phase = fic_packed_axis_update(e, rate[i], e_max_held, phase_held, axis[a], i, continuous, passive)
                else:  # the VIC: the constant part here, the variable part once the tank has paid for it
                    k_min = constant[a, i]
                    variable[i], e_max, phase = scheduled_variable_force(e, rate[i], e_max_held, phase_held, axis[a], i, continuous, k_min)
                    f = k_min * e
                axis_state[a, STATE_E_MAX, i] = e_max
                axis_state[a, STATE_PHASE, i] = phase
            spring[i] = f
        damped_velocity(a, reference, v, R, R_d, velocity_error, u)
        if law == LAW_VIC_TANK:
            for i in range(6):
                port[i] = -rate[i]
            tank_step(a, variable, port, u, damping[a], tank, tank_params)
            for i in range(6):
                spring[i] += variable[i]
        law_power = 0.0  # the rotational field's power taken in from the robot, W
        for i in range(3):
            law_power += spring[3 + i] * rate[3 + i]
        map_rotational_law(a, axis_state, spring, so3_scratch)
        if law == LAW_FIC:
            bound_rotational_torque(a, law_power, spring[3:], axis[a], bound, dt)
        # The wrench: the law, damping (paper eq. 4: -D xdot; or on the velocity error), feed-forward.
        for i in range(6):
            damping_force = 0.0
            for j in range(6):
                damping_force += damping[a, i, j] * u[j]
            w[i] = spring[i] - damping_force + reference[a, REF_WRENCH + i]
            axis_state[a, STATE_WRENCH, i] = w[i]
            port[i] = spring[i] - damping_force if velocity_error else spring[i]
        reference_side_effort(a, port, R, R_d, axis_state)
        # Null-space posture torque, projected with I - J^T (J J^T)^-1 J.
        posture_torque(a, qpos, qvel, index, joint, null_kp, null_kd, tn)
        jacobian_product(J, tn, Jtn)
        for r in range(6):  # the lower triangle, all the Cholesky solve reads
            for r2 in range(r + 1):
                acc2 = 0.0
                for c in range(ARM_DOF):
                    acc2 += J[r, c] * J[r2, c]
                JJt[r, r2] = acc2
            JJt[r, r] += JJT_REGULARISATION
        _solve_spd_6(JJt, Jtn, y)
        write_arm_torque(a, J, w, y, tn, bias, index, max_step, joint, tau, ctrl, ctrl_index)


class TaskSpaceImpedanceController:
    """Common structure of FIC and IC for ``n_arms`` arms at a fixed tick ``dt`` (s).

    Subclasses pick the per-axis law. ``compute`` reads a :class:`RobotState` and a
    :class:`TaskReference` and returns the joint torques (n_arms, 7), N m; pass ``ctrl`` and
    ``ctrl_index`` to also write them straight into an actuator buffer (MuJoCo's
    ``data.ctrl``) without a Python-level copy.
    """

    name: str = ""
    _law: int = LAW_CONSTANT
    reads_mass_matrix: bool = False  # whether the torque law reads RobotState.mass

    def __init__(
        self,
        params: ControllerParams | None = None,
        n_arms: int = 1,
        dt: float = 0.001,
        damping: np.ndarray | None = None,
        tools: Sequence[str] | None = None,
    ) -> None:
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
        self.tools = None if tools is None else tuple(tools)
        if self.tools is not None and len(self.tools) != n_arms:
            raise ValueError(f"tools needs one tool per arm ({n_arms}), got {self.tools}")
        self._posture_apparent_mass: np.ndarray | None = None  # (n_arms, 6), computed when first needed
        self._default_axis = np.ascontiguousarray(np.broadcast_to(params.gains.packed_axes(), (n_arms, N_AXIS_ROWS, 6)))
        self._axis = self._default_axis.copy()
        self._scalars = np.zeros(N_SCALARS)
        self._scalars[SCALAR_LAW] = float(self._law)
        self._scalars[SCALAR_CONTINUOUS] = 1.0 if params.gains.continuous else 0.0
        self._scalars[SCALAR_NULL_KP] = params.null_space.kp
        self._scalars[SCALAR_NULL_KD] = params.null_space.kd
        self._scalars[SCALAR_MAX_TORQUE_STEP] = params.limits.rate * dt
        self._scalars[SCALAR_PASSIVE] = 1.0 if params.gains.passive else 0.0
        self._scalars[SCALAR_DAMP_VELOCITY_ERROR] = 1.0 if params.gains.damps_velocity_error else 0.0
        self._scalars[SCALAR_DT] = dt
        self._joint = np.empty((n_arms, N_JOINT_ROWS, ARM_DOF))
        self._joint[:, JOINT_POSTURE] = params.null_space.posture
        self._joint[:, JOINT_TORQUE_LIMIT] = params.limits.torque
        self.damping = self._arm_damping(params, n_arms, damping)
        self._default_damping = self.damping.copy()
        self._constant_stiffness = self._default_axis[:, AXIS_K_ZETA].copy()
        self._axis_state = np.zeros((n_arms, N_STATE_ROWS, 6))
        self._tank = np.zeros((n_arms, N_TANK_ROWS))
        self._tank_params = np.zeros(N_TANK_PARAMS)
        self._tank_params[TANK_BOUND] = params.tank.bound
        self._tank_params[TANK_FLOOR] = params.tank.floor
        self._tank_params[TANK_DT] = dt
        self._bound = np.zeros((n_arms, N_BOUND_ROWS))
        self.torque = np.zeros((n_arms, ARM_DOF))
        self._no_ctrl = np.zeros(1)
        self._no_ctrl_index = np.zeros((n_arms, 0), dtype=np.int64)
        self._work = np.zeros((N_WORK_ROWS, ARM_DOF))  # the kernel's scratch
        self._call: KernelCall | None = None  # compute()'s call for the inputs it last had (held, so never stale)
        self._call_inputs: tuple[object, ...] = ()
        self.reset(np.zeros((n_arms, ARM_DOF)))

    @staticmethod
    def _arm_damping(params: ControllerParams, n_arms: int, damping: np.ndarray | None) -> np.ndarray:
        """(n_arms, 6, 6) task-space damping: ``damping`` when given (n_arms, 6, 6), else the
        gains' D on the diagonal."""
        if damping is None:
            return np.tile(np.diag(np.asarray(params.gains.damping, dtype=np.float64)), (n_arms, 1, 1))
        d = np.array(damping, dtype=np.float64)
        if d.shape != (n_arms, 6, 6) or not np.all(np.isfinite(d)):
            raise ValueError(f"damping must be ({n_arms}, 6, 6) finite values, got {d.shape}")
        if not np.allclose(d, np.swapaxes(d, 1, 2)) or np.any(np.linalg.eigvalsh(d) < 0.0):
            raise ValueError("damping must be symmetric positive semi-definite per arm (it must dissipate)")
        return d

    @property
    def e_max(self) -> np.ndarray:
        """(n_arms, 6) signed largest error of each axis' current excursion (m, rad)."""
        return self._axis_state[:, STATE_E_MAX]

    @property
    def phase(self) -> np.ndarray:
        """(n_arms, 6) FIC phase per axis: 1 divergence, 0 convergence (IC: always 1)."""
        return self._axis_state[:, STATE_PHASE].astype(np.int64)

    @property
    def error(self) -> np.ndarray:
        """(n_arms, 6) task-space error ``(x_d - x, log(R_d R^T))`` of the last tick (m, rad)."""
        return self._axis_state[:, STATE_ERROR]

    @property
    def wrench(self) -> np.ndarray:
        """(n_arms, 6) commanded task wrench ``G(e) F(e) - D u + F_ff`` of the last tick (N,
        N m; world frame, what ``J^T`` maps to joint torques)."""
        return self._axis_state[:, STATE_WRENCH]

    @property
    def reference_effort(self) -> np.ndarray:
        """(n_arms, 6) each arm's effort on its set-point in the last tick (N, N m; world
        frame): the power the controller takes in from a set-point moving with twist
        ``(xdot_d, omega_d)`` is this times that twist (:func:`reference_side_effort`);
        what the passivity observer reads."""
        return self._axis_state[:, STATE_COUPLING]

    def arm_info(self, arm: int) -> dict[str, float]:
        """What the controller reports about arm ``arm`` beyond its wrench and phase (the
        env's ``info[<arm>]``); nothing for a controller without internal storage."""
        return {}

    @property
    def stiffness(self) -> np.ndarray:
        """(n_arms, 6) the stiffness K_zeta each arm's law uses now (N/m, N m/rad)."""
        return self._axis[:, AXIS_K_ZETA]

    def set_impedance(self, arm: int, stiffness: np.ndarray, damping_ratio: np.ndarray) -> None:
        """Command arm ``arm``'s stiffness K_zeta (6,), N/m and N m/rad, and damping ratio
        (6,) within ``params.impedance``; it holds until the next call or :meth:`reset`.
        The FIC's ``beta`` follows K_zeta; the damping is ``2 zeta sqrt(K_zeta m_i)``
        with ``m_i`` the apparent mass along the axis at the posture
        (:func:`posture_apparent_mass`; needs the arms' tools)."""
        if not 0 <= arm < self.n_arms:
            raise ValueError(f"arm must be in [0, {self.n_arms}), got {arm}")
        k = np.asarray(stiffness, dtype=np.float64)
        zeta = np.asarray(damping_ratio, dtype=np.float64)
        if k.shape != (6,) or zeta.shape != (6,) or not (np.all(np.isfinite(k)) and np.all(np.isfinite(zeta))):
            raise ValueError(f"stiffness and damping_ratio need 6 finite values each, got shapes {k.shape}, {zeta.shape}")
        self.params.check_impedance_range()
        r = self.params.impedance
        low, high = np.asarray(r.stiffness_low), np.asarray(r.stiffness_high)
        if np.any(k < low * (1.0 - 1e-12)) or np.any(k > high * (1.0 + 1e-12)):
            raise ValueError(f"stiffness {k} outside the validated range [{r.stiffness_low}, {r.stiffness_high}]")
        if np.any(zeta < r.damping_ratio_low * (1.0 - 1e-12)) or np.any(zeta > r.damping_ratio_high * (1.0 + 1e-12)):
            raise ValueError(f"damping_ratio {zeta} outside the validated range [{r.damping_ratio_low}, {r.damping_ratio_high}]")
        self._apply_impedance(arm, np.clip(k, low, high), np.clip(zeta, r.damping_ratio_low, r.damping_ratio_high))

    def _apply_impedance(self, arm: int, stiffness: np.ndarray, damping_ratio: np.ndarray) -> None:
        """Write a validated impedance into the arm's packed law (in place: the kernel call
        holds these arrays)."""
        axis = self._axis[arm]
        axis[AXIS_K_ZETA] = stiffness
        axis[AXIS_BETA] = np.log(axis[AXIS_F_MAX] / axis[AXIS_X_B] - stiffness) / axis[AXIS_X_B] ** 2
        self.damping[arm] = np.diag(2.0 * damping_ratio * np.sqrt(stiffness * self.posture_apparent_mass()[arm]))

    def posture_apparent_mass(self) -> np.ndarray:
        """(n_arms, 6) each arm's apparent mass along each axis, the others free, at the
        null-space posture (kg, kg m^2), from its tool (:func:`posture_apparent_mass`)."""
        if self.tools is None:
            raise ValueError(f"controller {self.name!r} was built without the arms' tools; they set its inertia-based damping")
        if self._posture_apparent_mass is None:
            self._posture_apparent_mass = posture_apparent_mass(self.params, self.tools)
        return self._posture_apparent_mass

    def restore_impedance(self) -> None:
        """Back to the configured stiffness and damping (every :meth:`reset` does this)."""
        self._axis[:] = self._default_axis
        self.damping[:] = self._default_damping

    def reset(self, initial_torque: np.ndarray) -> None:
        """Clear the law's state; the rate clamp starts from ``initial_torque`` (n_arms, 7)."""
        initial_torque = np.asarray(initial_torque, dtype=np.float64)
        if initial_torque.shape != (self.n_arms, ARM_DOF):
            raise ValueError(f"initial_torque must have shape {(self.n_arms, ARM_DOF)}, got {initial_torque.shape}")
        self._axis_state[:] = 0.0
        self._axis_state[:, STATE_PHASE] = DIVERGENCE
        self.restore_impedance()
        self._tank[:] = 0.0
        self._tank[:, TANK_ENERGY] = self.params.tank.initial
        self._tank[:, TANK_SCALE] = 1.0
        self._bound[:] = 0.0
        self._bound[:, BOUND_SCALE] = 1.0
        self.torque[:] = initial_torque

    def compute(
        self,
        state: RobotState,
        reference: TaskReference,
        ctrl: np.ndarray | None = None,
        ctrl_index: np.ndarray | None = None,
    ) -> np.ndarray:
        """Joint torques (n_arms, 7), N m, for one tick; the returned array is internal state."""
        inputs = (state, reference, ctrl, ctrl_index)
        if self._call is None or any(a is not b for a, b in zip(inputs, self._call_inputs, strict=True)):
            self._call, self._call_inputs = self.tick_call(state, reference, ctrl, ctrl_index), inputs
        self._call()
        return self.torque

    def tick_call(
        self,
        state: RobotState,
        reference: TaskReference,
        ctrl: np.ndarray | None = None,
        ctrl_index: np.ndarray | None = None,
    ) -> KernelCall:
        """The kernel call of one tick of :meth:`compute` for these inputs, which it reads
        in place each time it runs (the torques land in :attr:`torque` and ``ctrl``)."""
        ctrl = self._no_ctrl if ctrl is None else ctrl
        ctrl_index = self._no_ctrl_index if ctrl_index is None else ctrl_index
        self._check_inputs(state, reference, ctrl, ctrl_index)  # the compiled kernel does no bounds checks
        arguments = (
            state.qpos, state.qvel, state.bias, state.site_pos, state.site_mat, state.jacobian, state.packed_index,
            reference.packed, self._axis, self._scalars, self._joint, self.damping, self._constant_stiffness,
            self._axis_state, self._tank, self._tank_params, self._bound, self.torque, ctrl, ctrl_index, self._work,
        )  # fmt: skip
        return KernelCall(task_space_torque_kernel, arguments)

    def _check_inputs(self, state: RobotState, reference: TaskReference, ctrl: np.ndarray, ctrl_index: np.ndarray) -> None:
        n = self.n_arms
        if state.n_arms != n or reference.packed.shape != (n, REFERENCE_SIZE):
            raise ValueError(f"controller for {n} arm(s) got a state of {state.n_arms} and a reference of {reference.packed.shape[0]}")
        if ctrl_index.shape[0] != n or ctrl_index.shape[1] not in (0, ARM_DOF):
            raise ValueError(f"ctrl_index must have shape ({n}, {ARM_DOF}), got {ctrl_index.shape}")
        if ctrl_index.size and (ctrl_index.min() < 0 or ctrl_index.max() >= ctrl.shape[0]):
            raise ValueError(f"ctrl_index out of range for a ctrl vector of {ctrl.shape[0]}")


class FractalImpedanceController(TaskSpaceImpedanceController):
    """Fractal Impedance Control: per-axis divergence/convergence stiffness (paper eq. 1-4)."""

    name = "fic"
    _law = LAW_FIC

    def arm_info(self, arm: int) -> dict[str, float]:
        """The rotational effort bound (:func:`bound_rotational_torque`): the last tick's
        scale of the mapped torque (1: not bound) and the energy the law's account has
        booked beyond what the bounded torque exchanged (J)."""
        row = self._bound[arm]
        return {"rotation_bound_scale": float(row[BOUND_SCALE]), "rotation_bound_deficit": float(row[BOUND_DEFICIT])}


class ImpedanceController(TaskSpaceImpedanceController):
    """Classic impedance control with the constant stiffness K_zeta (paper eq. 10)."""

    name = "ic"
    _law = LAW_CONSTANT


class VariableImpedanceTankController(TaskSpaceImpedanceController):
    """Variable-stiffness impedance control kept passive by one energy tank per arm
    (Ferraguti et al. 2013, 2015), its stiffness scheduled to follow the FIC's
    (:mod:`controllers.energy_tank`): ``K_zeta e`` plus the FIC's extra stiffness as far as
    the tank pays for it. With the tank at its floor it is the IC. Tank bound, floor and
    initial energy: ``params.tank`` (:class:`controllers.params.EnergyTankParams`)."""

    name = "vic_tank"
    _law = LAW_VIC_TANK

    def _apply_impedance(self, arm: int, stiffness: np.ndarray, damping_ratio: np.ndarray) -> None:
        """A commanded stiffness is variable: the constant part drops to the range's lowest
        stiffness, and the tank pays for all above it."""
        super()._apply_impedance(arm, stiffness, damping_ratio)
        self._constant_stiffness[arm] = self.params.impedance.stiffness_low

    def restore_impedance(self) -> None:
        super().restore_impedance()
        self._constant_stiffness[:] = self._default_axis[:, AXIS_K_ZETA]

    @property
    def tank_energy(self) -> np.ndarray:
        """(n_arms,) energy ``T`` in each arm's tank, J."""
        return self._tank[:, TANK_ENERGY]

    @property
    def tank_state(self) -> np.ndarray:
        """(n_arms,) tank state ``x_t = sqrt(2 T)``, sqrt(J)."""
        return np.sqrt(2.0 * self._tank[:, TANK_ENERGY])

    def arm_info(self, arm: int) -> dict[str, float]:
        """The tank's energy (J), the share of the scheduled variable force it paid for in
        the last tick (1: all, 0: none, the tank at its floor), the power the variable part
        delivered and the damping dissipated in that tick (W)."""
        row = self._tank[arm]
        return {
            "tank_energy": float(row[TANK_ENERGY]),
            "tank_scale": float(row[TANK_SCALE]),
            "tank_variable_power": float(row[TANK_VARIABLE_POWER]),
            "tank_dissipated_power": float(row[TANK_DISSIPATED_POWER]),
        }


class CriticallyDampedImpedanceController(ImpedanceController):
    """Classic impedance control with the same stiffness ``K_zeta`` and, per arm, the
    critical damping matrix ``D = 2 Lambda sqrt(A K)`` of the arm and its tool at the
    null-space posture (:func:`critical_damping`), which damps every mode of the coupled
    task-space dynamics critically: the fair IC baseline. With the authors' 2.5 N s/m
    the paper's IC has damping ratios near 0.1."""

    name = "ic_critical"


def posture_inverse_inertia(params: ControllerParams, tools: Sequence[str]) -> np.ndarray:
    """(len(tools), 6, 6) ``J M^-1 J^T`` of a Panda carrying each tool at the null-space
    posture, from pinocchio: the task-space inverse inertia (1/kg, 1/(kg m), 1/(kg m^2)).
    Its diagonal entry ``i`` is the inverse of the apparent mass along axis ``i`` when the
    other five axes are free; the diagonal of its inverse ``Lambda`` is the apparent mass
    with the other five held."""
    from controllers.robot_model import PandaModel  # pinocchio loads only when asked

    matrices = []
    for tool in tools:
        model = PandaModel(tool)
        q = np.zeros(model.nq)  # a hand's fingers (joints 8-9) closed: their mass counts, not their place
        q[:ARM_DOF] = params.null_space.posture
        J = model.jacobian(q)
        matrices.append(J @ np.linalg.solve(model.mass_matrix(q), J.T))
    return np.stack(matrices)


def posture_apparent_mass(params: ControllerParams, tools: Sequence[str]) -> np.ndarray:
    """(len(tools), 6) the apparent mass of a Panda's tool along each task axis with the
    other five axes free, ``1 / (J M^-1 J^T)_ii``, at the null-space posture (kg, kg m^2):
    what a push along that axis alone accelerates (0.96 kg along x with the Dremel, where
    ``Lambda_ii``, the mass with the other axes held, is 11 kg)."""
    return 1.0 / np.stack([np.diag(a) for a in posture_inverse_inertia(params, tools)])


def critical_rate_matrix(inverse_inertia: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
    """(6, 6) ``sqrt(A K)`` for a task-space inverse inertia ``A`` (6, 6) and a diagonal
    stiffness ``K`` (6,): the modes of ``e'' + 2 sqrt(A K) e' + A K e = 0`` are each
    critically damped. ``A K`` is similar to the symmetric ``K^1/2 A K^1/2`` (positive
    definite), whose square root is taken from its eigen-decomposition."""
    root_k = np.sqrt(np.asarray(stiffness, dtype=np.float64))
    values, vectors = np.linalg.eigh(root_k[:, None] * inverse_inertia * root_k[None, :])
    symmetric_root = (vectors * np.sqrt(np.maximum(values, 0.0))) @ vectors.T
    return symmetric_root / root_k[:, None] * root_k[None, :]


def critical_damping(params: ControllerParams, tools: Sequence[str]) -> np.ndarray:
    """(len(tools), 6, 6) the critical task-space damping of a Panda carrying each tool, at
    the null-space posture (N s/m, N m s/rad): ``D = 2 Lambda sqrt(A K)``, ``A = J M^-1
    J^T = Lambda^-1``, so that every mode of ``Lambda e'' + D e' + K e = 0`` is critically
    damped (the double-diagonalisation design of Albu-Schaeffer, Ott, Frese and Hirzinger,
    ICRA 2003). A diagonal ``2 sqrt(K_i m_i)`` is critical for one axis alone and leaves the
    coupled modes of the Panda's inertia (condition number ~2500) ringing."""
    k = np.array([a.k_zeta for a in params.gains.axes])
    matrices = []
    for inverse_inertia in posture_inverse_inertia(params, tools):
        d = 2.0 * np.linalg.solve(inverse_inertia, critical_rate_matrix(inverse_inertia, k))
        matrices.append(0.5 * (d + d.T))  # symmetric in exact arithmetic
    return np.stack(matrices)
