"""The fair-comparison options: the Panda's joint friction and the critically damped IC."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg

from controllers import ControllerParams, TaskReference, TaskSpaceGains, make_controller
from controllers.params import DAMPING_ON
from controllers.robot_model import PandaModel
from scripted_operators import ViaPointReachOperator
from telecoop_envs import TeleCoopEnv, unwrap
from telecoop_envs.physics.joint_friction import JointFrictionParams

# Gaz et al. 2019 (the authors' franka_model.h), joint 4
PHI_4 = (1.2794, 5.5903, 0.036194)


def test_friction_is_the_published_sigmoid_zero_at_rest_and_dissipative() -> None:
    params = JointFrictionParams()
    velocity = np.linspace(-2.0, 2.0, 41)
    for qd in velocity:
        tau = params.torque(np.full(7, qd))
        phi1, phi2, phi3 = PHI_4
        assert tau[3] == pytest.approx(phi1 / (1 + np.exp(-phi2 * (qd + phi3))) - phi1 / (1 + np.exp(-phi2 * phi3)), rel=1e-12, abs=1e-15)
        assert np.all(tau * qd >= 0.0)  # it opposes motion, so the joints lose energy
    np.testing.assert_allclose(params.torque(np.zeros(7)), 0.0, atol=1e-15)


def test_the_env_applies_minus_the_friction_torque_on_every_arm_joint() -> None:
    env = gym.make("TeleCoop/ViaPointReach-v0", joint_friction=True)
    task = unwrap(env, TeleCoopEnv)
    env.action_space.seed(1)
    env.reset(seed=1)
    env.step(env.action_space.sample())
    for arm in task.arms:
        qvel = task.data.qvel[arm.dof_index]
        # qfrc_applied holds the last tick's friction (from that tick's velocities)
        assert np.any(np.abs(task.data.qfrc_applied[arm.dof_index]) > 1e-3)
        assert np.all(task.data.qfrc_applied[arm.dof_index] * qvel <= 1e-6)
    env.close()
    with pytest.raises(ValueError, match="joint_friction must be a bool"):
        gym.make("TeleCoop/ViaPointReach-v0", joint_friction="yes")
    with pytest.raises(ValueError, match="phi2 > 0"):
        JointFrictionParams(phi2=(0.0,) * 7)


def test_critical_damping_damps_every_mode_of_the_task_space_dynamics_critically() -> None:
    """``D = 2 Lambda sqrt(A K)`` at the posture (scipy's matrix square root here): every
    mode of ``Lambda e'' + D e' + K e = 0`` has damping ratio 1 (a double eigenvalue)."""
    env = gym.make("TeleCoop/DrillWood-v0", controller="ic_critical")
    task = unwrap(env, TeleCoopEnv)
    params = ControllerParams()
    k = np.array([a.k_zeta for a in params.gains.axes])
    for i, arm in enumerate(task.arms):
        model = PandaModel(arm.tool)
        q = np.zeros(model.nq)
        q[:7] = params.null_space.posture
        inertia = model.task_space_inertia(q)
        expected = 2.0 * inertia @ np.real(scipy.linalg.sqrtm(np.linalg.solve(inertia, np.diag(k))))
        np.testing.assert_allclose(task.controller.damping[i], expected, rtol=1e-6, atol=1e-6)
        # each mode: lambda^2 + 2 w lambda + w^2 = 0, so A D / 2 squared is A K
        rate = np.linalg.solve(inertia, task.controller.damping[i]) / 2.0
        np.testing.assert_allclose(rate @ rate, np.linalg.solve(inertia, np.diag(k)), rtol=1e-6, atol=1e-6)
    assert not np.allclose(task.controller.damping[0], task.controller.damping[1])  # Dremel and pad differ
    env.close()
    with pytest.raises(ValueError, match="needs the tool of each"):
        make_controller("ic_critical")


@pytest.mark.slow
def test_the_critically_damped_ic_settles_where_the_papers_ic_rings() -> None:
    """Frictionless joints, same stiffness, same targets: after 5 s the critically damped IC
    sits closer to each target than the lightly damped one (damping ratio ~0.05)."""
    settled = {}
    for name in ("ic", "ic_critical"):
        env = gym.make("TeleCoop/ViaPointReach-v0", controller=name, reset_noise_scale=0.0, joint_friction=False)
        operator = ViaPointReachOperator(env)
        obs, _ = env.reset(seed=2)
        for _ in range(49):  # the first target period, to just before the switch
            obs, _, _, _, info = env.step(operator.act(obs))
        settled[name] = float(np.max(info["target_error_pos"]))
        env.close()
    assert settled["ic_critical"] < 0.5 * settled["ic"]


@pytest.mark.parametrize("name", ["ic_critical", "osc"])
def test_velocity_error_damping_does_not_brake_a_tool_that_moves_with_its_set_point(name: str) -> None:
    """On the set-point (e = 0) and moving with its twist: damping on the velocity pushes
    back with ``D xdot_d`` (the OSC: ``Lambda k_d xdot_d``), damping on the velocity error
    with nothing."""
    model = PandaModel("dremel")
    q = np.array([0.2, -0.6, 0.1, -2.2, 0.15, 1.7, 0.6])
    dq = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2, 0.1])
    state = model.robot_state(q, dq)
    reference = TaskReference.zeros(1)
    reference.position[0] = state.site_pos[0]
    reference.rotation[0] = state.site_mat[0].reshape(3, 3)
    reference.twist[0] = model.jacobian(q) @ dq
    wrench = {}
    for damping_on in DAMPING_ON:
        controller = make_controller(name, ControllerParams(gains=TaskSpaceGains(damping_on=damping_on)), tools=["dremel"])
        controller.reset(np.zeros((1, 7)))
        controller.compute(state, reference)
        wrench[damping_on] = controller.wrench[0].copy()
    np.testing.assert_allclose(wrench["velocity_error"], 0.0, atol=1e-12)
    assert np.linalg.norm(wrench["velocity"][:3]) > 1.0  # N: the brake the absolute form puts on the path
