"""What the controllers' claims mean, through their own ticks: the FIC's rotational effort
stays within ``F_max`` per axis at every error up to pi and stays passive while bounded;
damping on the velocity error leaves a tool that turns with its set-point alone; and the
passivity observer books no power at perfect tracking but the dissipation a damping on the
tool's own velocity really has."""

from __future__ import annotations

import numpy as np
import pytest
from so3_reference import rotational_torque
from test_fic_so3_passivity import HELD_PHASES, _drive, _loop, _rotvec_to_matrices

from controllers import ControllerParams, RobotState, TaskReference, TaskSpaceGains, TorqueLimits, make_controller
from controllers.fic import divergence_force
from controllers.params import DAMPING_ON
from controllers.robot_model import PandaModel
from telecoop_envs.core.passivity_observer import N_ARM_PORTS, PORT_CONTROLLER, PORT_REFERENCE, arm_port_powers

DT = 0.001  # s
F_MAX_ROTATION = np.array([a.f_max for a in ControllerParams().gains.axes[3:]])  # N m: 30, 20, 20


def _identity_arm(rotation: np.ndarray, omega: np.ndarray) -> RobotState:
    """One arm whose tool Jacobian is the identity on its first six joints: the tool's
    orientation ``rotation`` (3, 3) and angular velocity ``omega`` (3,) rad/s, set directly."""
    state = RobotState(
        qpos=np.zeros(7), qvel=np.zeros(7), bias=np.zeros(7), site_pos=np.zeros((1, 3)), site_mat=rotation.reshape(1, 9).copy(),
        jacobian=np.hstack([np.eye(6), np.zeros((6, 1))])[None], mass=np.eye(7)[None], qpos_index=np.arange(7)[None],
        dof_index=np.arange(7)[None], site_index=np.array([0]),
    )  # fmt: skip
    state.qvel[3:6] = omega
    return state


ERRORS = [  # rotation vectors (rad) of R_d R^T, up to pi, about the axes the bound cares about
    np.array([0.0, 1.5, 0.0]),
    np.array([1.0, 1.0, 0.0]) * 2.5 / np.sqrt(2.0),
    np.array([0.3, 0.0, 3.05]),
    np.array([-1.2, 2.0, 1.9]),
    np.array([2.9, -0.8, 0.5]),
    np.array([0.5, 0.4, 0.3]),
]


@pytest.mark.parametrize("error", range(len(ERRORS)))
def test_the_fics_rotational_torque_stays_within_f_max_per_axis_at_every_error(error: int) -> None:
    """At rest, with the set-point at ``R_d = I`` and the tool at ``exp(-e)``: every
    component of the FIC's torque is within its ``F_max`` (30 N m about x, 20 about y and
    z); where the mapped law ``J_r(e)^-T F_r`` (written out independently) passes it, the
    torque is that law scaled back to the bound along the same direction."""
    e = ERRORS[error]
    controller = make_controller("fic")
    controller.reset(np.zeros((1, 7)))
    controller.compute(_identity_arm(_rotvec_to_matrices(-e[None])[0], np.zeros(3)), TaskReference.zeros(1))
    np.testing.assert_allclose(controller.error[0, 3:], e, atol=1e-9)
    torque = controller.wrench[0, 3:]
    assert np.all(np.abs(torque) <= F_MAX_ROTATION * (1.0 + 1e-12))
    axes = ControllerParams().gains.axes[3:]
    law = np.array([float(divergence_force(e[i], axes[i])) for i in range(3)])
    mapped = rotational_torque(e, law)
    scale = min(1.0, float(np.min(F_MAX_ROTATION / np.abs(mapped))))
    np.testing.assert_allclose(torque, scale * mapped, rtol=1e-9, atol=1e-12)
    if error in (1, 3, 4):  # errors across the axes, beyond x_b: the map passes F_max there
        assert np.max(np.abs(mapped) / F_MAX_ROTATION) > 1.1
        assert scale < 0.9


LARGE_LOOPS = [  # centre (rad), radius (rad), unit normal: out past x_b, up to about 2.9 rad
    (np.array([1.6, 0.6, 0.0]), 0.9, np.array([0.0, 0.0, 1.0])),
    (np.array([0.0, 1.8, 0.9]), 0.8, np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)),
]


@pytest.mark.slow
@pytest.mark.parametrize("held", [True, False], ids=["held phases", "switching phases"])
@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("loop", range(len(LARGE_LOOPS)))
def test_large_rotation_loops_stay_bounded_and_passive(loop: int, direction: int, held: bool) -> None:
    """Closed rotation loops that leave ``x_b`` far behind (where ``J_r^-T`` stretches the
    law by up to 2x): at every tick the torque is within ``F_max`` per axis, and the running
    work on the robot stays <= 1e-9 J, with the torque held over each tick. The bound acts
    on these loops (its scale drops below 0.9)."""
    centre, radius, normal = LARGE_LOOPS[loop]
    path = _loop(centre, radius, normal, direction, speed=0.08 if held else 0.3)
    controller = make_controller("fic", ControllerParams(gains=HELD_PHASES if held else TaskSpaceGains()))
    controller.reset(np.zeros((1, 7)))
    scales: list[float] = []
    original_compute = controller.compute

    def compute_and_record(
        state: RobotState, reference: TaskReference, ctrl: np.ndarray | None = None, ctrl_index: np.ndarray | None = None
    ) -> np.ndarray:
        torque = original_compute(state, reference, ctrl, ctrl_index)
        scales.append(controller.arm_info(0)["rotation_bound_scale"])
        return torque

    controller.compute = compute_and_record  # type: ignore[method-assign]
    work, spring, _ = _drive(controller, path)  # spring: the torque without the damping
    assert np.all(np.abs(spring) <= F_MAX_ROTATION * (1.0 + 1e-9))
    assert work.max() <= 1e-9
    assert min(scales) < 0.9


@pytest.mark.parametrize("offset", [0.1, 0.3, 0.6])
@pytest.mark.parametrize("controller_name", ["ic", "fic", "osc"])
def test_velocity_error_damping_leaves_a_tool_turning_with_its_set_point_alone(offset: float, controller_name: str) -> None:
    """The set-point turns at 0.5 rad/s about a tilted axis; the tool turns with it at a
    constant offset (``omega = E^T omega_d``, so ``E = R_d R^T`` stays constant). Damping on
    the velocity error then adds nothing: the wrench is the one the same offset gets at
    rest. Damping on the velocity brakes it (the IC: 0.125-0.74 N m at these offsets
    before the fix, with the damping on ``omega - omega_d``)."""
    model = PandaModel("dremel")
    q = np.array([0.2, -0.6, 0.1, -2.2, 0.15, 1.7, 0.6])
    reference = TaskReference.zeros(1)
    offset_vector = offset * np.array([0.6, -0.48, 0.64])
    wrench = {}
    for moving in (False, True):
        omega_d = np.array([0.1, 0.5, -0.2]) if moving else np.zeros(3)
        state = model.robot_state(q, np.zeros(7))
        R = state.site_mat[0].reshape(3, 3)
        E = _rotvec_to_matrices(offset_vector[None])[0]
        reference.position[0] = state.site_pos[0]
        reference.rotation[0] = E @ R
        omega = E.T @ omega_d  # the tool keeps the offset
        J = model.jacobian(q)
        dq = np.linalg.pinv(J) @ np.r_[np.zeros(3), omega]
        state = model.robot_state(q, dq)
        reference.twist[0] = np.r_[J[:3] @ dq, omega_d]
        for damping_on in DAMPING_ON:
            params = ControllerParams(gains=TaskSpaceGains(damping_on=damping_on))
            controller = make_controller(controller_name, params, tools=["dremel"])
            controller.reset(np.zeros((1, 7)))
            controller.compute(state, reference)
            wrench[moving, damping_on] = controller.wrench[0].copy()
    np.testing.assert_allclose(wrench[True, "velocity_error"], wrench[False, "velocity_error"], atol=1e-9)
    assert np.linalg.norm(wrench[True, "velocity"][3:] - wrench[False, "velocity"][3:]) > 0.1  # N m


@pytest.mark.parametrize("damping_on", DAMPING_ON)
@pytest.mark.parametrize("controller_name", ["fic", "ic", "ic_critical", "vic_tank", "osc", "osc_robosuite"])
def test_the_observer_books_no_power_at_perfect_tracking_but_real_dissipation(controller_name: str, damping_on: str) -> None:
    """The tool on its set-point and moving with it (translating and turning). The
    reference port's power is zero for every controller and damping form; the controller
    port's is zero with damping on the velocity error, and with damping on the velocity it
    is the dissipation that damping really has, ``v . D v`` (the OSCs: ``v . Lambda k_d
    v``). Before, the observer rebuilt the spring as ``wrench + D v``: +-1.6 W here with
    damping on the velocity error, and the IC's ``D`` for the OSCs."""
    model = PandaModel("dremel")
    q = np.array([0.2, -0.6, 0.1, -2.2, 0.15, 1.7, 0.6])
    twist = np.array([0.05, -0.03, 0.04, 0.2, -0.1, 0.15])  # m/s, rad/s
    J, M = model.jacobian(q), model.mass_matrix(q)[:7, :7]
    if controller_name.startswith("osc"):  # the dynamically consistent inverse: N q' = 0 for the OSC's projector
        inverse_mass_jt = np.linalg.solve(M, J.T)
        dq = inverse_mass_jt @ np.linalg.solve(J @ inverse_mass_jt, twist)
    else:  # the minimum-norm inverse: N q' = 0 for the impedance controllers' projector
        dq = np.linalg.pinv(J) @ twist
    state = model.robot_state(q, dq)
    reference = TaskReference.zeros(1)
    reference.position[0] = state.site_pos[0]
    reference.rotation[0] = state.site_mat[0].reshape(3, 3)
    reference.twist[0] = twist
    previous = TaskReference.zeros(1)  # where the set-point was one tick ago
    previous.position[0] = state.site_pos[0] - twist[:3] * DT
    previous.rotation[0] = _rotvec_to_matrices(-twist[None, 3:] * DT)[0] @ reference.rotation[0]
    unclamped = TorqueLimits(torque=(1e6,) * 7, rate=1e12)  # the clamps' own work is not what this tests
    params = ControllerParams(gains=TaskSpaceGains(damping_on=damping_on), limits=unclamped)
    controller = make_controller(controller_name, params, tools=["dremel"])
    controller.reset(np.zeros((1, 7)))
    controller.compute(state, reference)
    power = np.zeros(N_ARM_PORTS)
    arm_port_powers(
        state.jacobian, state.qvel, state.bias, state.dof_index, np.vstack([state.site_pos, state.site_pos]),
        np.array([[0, 1]]), controller.torque, controller.reference_effort, reference.packed, np.zeros((1, 6)),
        previous.packed, DT, power,
    )  # fmt: skip
    assert abs(power[PORT_REFERENCE]) < 1e-6  # W (the set-point's turn over a tick, to first order)
    if damping_on == "velocity_error":
        assert abs(power[PORT_CONTROLLER]) < 1e-6
    else:
        damping_force = controller.wrench[0] - controller.reference_effort[0]  # only the damping is left at e = 0
        dissipation = -float(damping_force @ twist)
        assert dissipation > 1e-3  # W: a real dissipation, booked as power into the controller
        assert power[PORT_CONTROLLER] == pytest.approx(dissipation, rel=1e-6)
