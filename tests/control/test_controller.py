"""The compiled torque law against paper eq. 4/10 computed with numpy from pinocchio."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import gymnasium as gym
import numpy as np
import pytest
from fic_reference import axis_update
from so3_reference import rotation_vector_rate, rotational_torque

from controllers import ControllerParams, TorqueLimits, make_controller
from controllers.fic import CONVERGENCE, DIVERGENCE, divergence_force
from controllers.impedance import JJT_REGULARISATION
from controllers.params import PANDA_TORQUE_LIMITS, TaskSpaceGains
from controllers.robot_description import panda_description_dir
from controllers.robot_model import PandaModel
from controllers.so3 import orientation_error, rotvec_to_matrix
from controllers.state import TaskReference
from telecoop_envs import TeleCoopEnv, unwrap

Q = np.array([0.2, -0.6, 0.1, -2.2, 0.15, 1.7, 0.6])
DQ = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2, 0.1])
NO_RATE_LIMIT = ControllerParams(limits=TorqueLimits(rate=1e12))


def _reference(pm: PandaModel, offset: np.ndarray, tilt: np.ndarray) -> TaskReference:
    position, rotation = pm.tool_pose(Q)
    ref = TaskReference.zeros(1)
    ref.position[0] = position + offset
    ref.rotation[0] = rotvec_to_matrix(tilt) @ rotation
    return ref


def _numpy_torque(pm: PandaModel, ref: TaskReference, force_law, params: ControllerParams) -> np.ndarray:
    """tau = J^T (G(e) F(e) - D xdot) + F_ND + (I - J^T (J J^T)^-1 J) tau_null, written
    plainly, ``G`` mapping the rotational law onto SO(3) (``J_r(e_r)^-T``).

    J J^T carries the controller's tiny Tikhonov term (1e-8 m^2), which keeps the projector
    defined at singularities; without it the two differ by ~1e-7 relative.
    """
    position, rotation = pm.tool_pose(Q)
    J = pm.jacobian(Q)
    e = np.concatenate([ref.position[0] - position, orientation_error(ref.rotation[0], rotation)])
    xdot = J @ DQ
    law = force_law(e)
    law[3:] = rotational_torque(e[3:], law[3:])
    wrench = law - np.array(params.gains.damping) * xdot
    ns = params.null_space
    tau_null = ns.kp * (np.array(ns.posture) - Q) - ns.kd * DQ
    projector = np.eye(7) - J.T @ np.linalg.solve(J @ J.T + JJT_REGULARISATION * np.eye(6), J)
    return J.T @ wrench + pm.nonlinear_effects(Q, DQ) + projector @ tau_null


@pytest.mark.parametrize("name", ["ic", "fic"])
def test_kernel_matches_the_equation(name: str) -> None:
    pm = PandaModel("dremel")
    params = NO_RATE_LIMIT
    ref = _reference(pm, np.array([0.02, -0.01, 0.03]), np.array([0.05, -0.1, 0.02]))
    controller = make_controller(name, params)
    controller.reset(np.zeros((1, 7)))
    tau = controller.compute(pm.robot_state(Q, DQ), ref)
    axes = params.gains.axes
    if name == "ic":
        law = lambda e: np.array([a.k_zeta for a in axes]) * e  # noqa: E731
    else:  # first tick from rest: every axis diverges, F = K_d(e) e
        law = lambda e: np.array([divergence_force(ei, a) for ei, a in zip(e, axes, strict=True)])  # noqa: E731
    np.testing.assert_allclose(tau[0], _numpy_torque(pm, ref, law, params), rtol=1e-9, atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("law", ["passive", "paper"])
@pytest.mark.parametrize("variant", ["energy", "continuous"])
def test_kernel_matches_the_stateful_law_along_a_moving_reference(variant: str, law: str) -> None:
    """Tick by tick along a reference that moves with a desired twist while the arm moves:
    the error rate (desired twist - J qdot on translation, the rotation vector's rate on
    rotation) sets the phases, both phases occur, and every tick's torque equals paper eq. 4
    with the stateful FIC law computed in plain Python, its rotational part mapped onto SO(3)."""
    pm = PandaModel("dremel")
    gains = TaskSpaceGains(convergence=variant, law=law)
    params = ControllerParams(gains=gains, limits=TorqueLimits(rate=1e12))
    controller = make_controller("fic", params)
    controller.reset(np.zeros((1, 7)))
    x0, R0 = pm.tool_pose(Q)
    dt, omega = 0.001, 2.0 * np.pi
    amplitude = np.array([0.04, 0.07, 0.03])  # m: inside and beyond x_b = 5 cm
    e_max, phase = np.zeros(6), np.full(6, DIVERGENCE)
    phases_seen: set[int] = set()
    for k in range(1500):
        t = k * dt
        q = Q + 0.05 * np.sin(omega * t + np.arange(7))
        dq = 0.05 * omega * np.cos(omega * t + np.arange(7))
        ref = TaskReference.zeros(1)
        ref.position[0] = x0 + amplitude * np.sin(omega * t * np.array([1.0, 1.3, 0.7]))
        ref.twist[0, :3] = amplitude * omega * np.array([1.0, 1.3, 0.7]) * np.cos(omega * t * np.array([1.0, 1.3, 0.7]))
        ref.rotation[0] = rotvec_to_matrix(np.array([0.2, -0.1, 0.3]) * np.sin(omega * t)) @ R0
        ref.twist[0, 3:] = np.array([0.1, 0.2, -0.1]) * np.cos(omega * t)  # not the rotation's own rate: any omega_d will do
        tau = controller.compute(pm.robot_state(q, dq), ref)[0]
        position, rotation = pm.tool_pose(q)
        J = pm.jacobian(q)
        e = np.concatenate([ref.position[0] - position, orientation_error(ref.rotation[0], rotation)])
        twist = J @ dq
        rate = np.concatenate(
            [ref.twist[0, :3] - twist[:3], rotation_vector_rate(e[3:], rotation, ref.rotation[0], twist[3:], ref.twist[0, 3:])]
        )
        force = np.empty(6)
        for i, axis in enumerate(gains.axes):
            force[i], e_max[i], phase[i] = axis_update(e[i], rate[i], e_max[i], phase[i], axis, gains, i)
        phases_seen.update(int(p) for p in phase)
        np.testing.assert_array_equal(controller.phase[0], phase)
        force[3:] = rotational_torque(e[3:], force[3:])
        wrench = force - np.array(gains.damping) * twist
        ns = params.null_space
        projector = np.eye(7) - J.T @ np.linalg.solve(J @ J.T + JJT_REGULARISATION * np.eye(6), J)
        expected = J.T @ wrench + pm.nonlinear_effects(q, dq) + projector @ (ns.kp * (np.array(ns.posture) - q) - ns.kd * dq)
        limits = np.array(params.limits.torque)
        np.testing.assert_allclose(tau, np.clip(expected, -limits, limits), rtol=1e-9, atol=1e-9)
    assert phases_seen == {DIVERGENCE, CONVERGENCE}


def test_fic_and_ic_differ_only_beyond_small_errors() -> None:
    pm = PandaModel("pad")
    small = _reference(pm, np.array([0.002, 0.0, 0.0]), np.zeros(3))
    large = _reference(pm, np.array([0.049, 0.0, 0.0]), np.zeros(3))
    wrenches = {}
    for name in ("ic", "fic"):
        for label, ref in (("small", small), ("large", large)):
            c = make_controller(name, NO_RATE_LIMIT)
            c.reset(np.zeros((1, 7)))
            c.compute(pm.robot_state(Q, np.zeros(7)), ref)
            wrenches[name, label] = c.wrench[0, 0]
    assert wrenches["fic", "small"] == pytest.approx(wrenches["ic", "small"], rel=0.02)
    assert wrenches["fic", "large"] > 2.5 * wrenches["ic", "large"]


def test_torque_and_rate_limits_hold_under_a_huge_error() -> None:
    pm = PandaModel("hand")
    q = np.concatenate([Q, [0.02, 0.02]])
    state = pm.robot_state(q, np.zeros(9))
    ref = TaskReference.zeros(1)
    ref.position[0] = state.site_pos[0] + np.array([5.0, -5.0, 5.0])
    ref.rotation[0] = rotvec_to_matrix(np.array([0.0, 3.0, 0.0]))
    limits = np.array(PANDA_TORQUE_LIMITS)
    for name in ("ic", "fic"):
        c = make_controller(name, ControllerParams(), dt=0.001)
        c.reset(np.zeros((1, 7)))
        previous = np.zeros(7)
        for _ in range(400):
            tau = c.compute(state, ref).copy()
            assert np.all(np.abs(tau[0]) <= limits + 1e-12)
            assert np.all(np.abs(tau[0] - previous) <= 1000.0 * 0.001 + 1e-12)
            previous = tau[0]
        # The clamp was really active: at least one joint sits at its limit.
        assert np.any(np.isclose(np.abs(previous), limits))


def test_unknown_controller_and_bad_params_raise() -> None:
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        make_controller("pid")
    with pytest.raises(TypeError, match="ControllerParams"):
        make_controller("fic", params={"k": 1})  # type: ignore[arg-type]  # the wrong type is the point
    with pytest.raises(ValueError, match=r"TorqueLimits\.torque"):
        TorqueLimits(torque=(1.0,) * 6)
    with pytest.raises(ValueError, match="initial_torque"):
        make_controller("ic", n_arms=2).reset(np.zeros((1, 7)))


def _run_steps(env, n: int, left_goal=None, right_goal=None):
    u = unwrap(env, TeleCoopEnv)
    position = u.trajectory.goal_position.copy()
    if left_goal is not None:
        position[0] = left_goal
    if right_goal is not None:
        position[1] = right_goal
    action = u.action_map.encode(position, u.trajectory.goal_rotation, u.tool_command)
    for _ in range(n):
        env.step(action)


@pytest.mark.parametrize("controller", ["fic", "ic"])
def test_both_arms_respond_independently(controller: str) -> None:
    env = gym.make("TeleCoop/ViaPointReach-v0", controller=controller, reset_noise_scale=0.0)
    u = unwrap(env, TeleCoopEnv)
    env.reset(seed=0)
    _run_steps(env, 10)  # settle on the reset pose
    start = [u.tool_pose(i)[0] for i in range(2)]
    for moved in (0, 1):
        env.reset(seed=0)
        _run_steps(env, 10)
        goal = start[moved] + np.array([0.05, 0.08 * (1 - 2 * moved), -0.1])
        _run_steps(env, 40, **({"left_goal": goal} if moved == 0 else {"right_goal": goal}))
        still = 1 - moved
        # IC with the authors' light damping still rings after 4 s on the frictionless model.
        assert np.linalg.norm(u.tool_pose(moved)[0] - goal) < 0.03
        assert np.linalg.norm(u.tool_pose(still)[0] - start[still]) < 2e-3
    env.close()


def test_posture_default_is_the_panda_home() -> None:
    """The null-space posture is the "default" state of the Panda SRDF shipped with the
    robot description (the home pose franka_ros uses)."""
    srdf = ET.parse(panda_description_dir() / "srdf" / "panda.srdf").getroot()
    state = next(s for s in srdf.iter("group_state") if s.get("name") == "default")
    values = {j.attrib["name"]: float(j.attrib["value"]) for j in state.iter("joint")}
    home = [values[f"panda_joint{i}"] for i in range(1, 8)]
    np.testing.assert_allclose(ControllerParams().null_space.posture, home, atol=1e-12)


def test_mismatched_inputs_raise_instead_of_reading_out_of_bounds() -> None:
    pm = PandaModel("pad")
    state = pm.robot_state(Q, DQ)
    with pytest.raises(ValueError, match="controller for 2 arm"):
        make_controller("fic", n_arms=2).compute(state, TaskReference.zeros(2))
    with pytest.raises(ValueError, match="ctrl_index out of range"):
        make_controller("fic").compute(state, TaskReference.zeros(1), np.zeros(7), np.arange(3, 10)[None, :])
    with pytest.raises(ValueError, match="dof_index out of range"):
        fields = {k: v for k, v in state.__dict__.items() if k != "packed_index"}
        type(state)(**{**fields, "dof_index": state.dof_index + 5})
