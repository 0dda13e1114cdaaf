"""Operational-space control: the null space it projects into, the stiffness it matches,
the response it shapes, and its two gain settings."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from controllers import ControllerParams, OperationalSpaceController, TorqueLimits, make_controller
from controllers.impedance import posture_inverse_inertia
from controllers.linalg import thresholded_inverse, tracked_thresholded_inverse
from controllers.operational_space import (
    GAIN_KD,
    GAIN_KP,
    LAMBDA_RCOND,
    OSC_DAMPING_RATIO,
    ROBOSUITE_KP,
    RobosuiteOperationalSpaceController,
)
from controllers.robot_model import PandaModel
from controllers.state import TaskReference
from telecoop_envs import TeleCoopEnv, unwrap

UNCLAMPED = ControllerParams(limits=TorqueLimits(torque=(1e6,) * 7, rate=1e12))
POSTURES = {
    "generic": np.array([0.2, -0.6, 0.1, -2.2, 0.15, 1.7, 0.6]),
    "wrist near singular (q6 = 0.01)": np.array([0.2, -0.6, 0.1, -2.2, 0.15, 0.01, 0.6]),
    "elbow near straight (q4 = -0.08)": np.array([0.0, 0.3, 0.0, -0.08, 0.0, 1.5, 0.8]),
}


@pytest.mark.parametrize("name", ["osc", "osc_robosuite"])
@pytest.mark.parametrize("posture", list(POSTURES))
def test_the_posture_torque_never_accelerates_the_tool(name: str, posture: str) -> None:
    """``J M^-1 N^T tau_null = 0`` to round-off, near singular postures too: the torque
    less its task part ``J^T F`` and the nonlinear effects is the projected posture torque,
    and it gives the tool no acceleration."""
    model = PandaModel("dremel")
    q = POSTURES[posture]
    dq = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2, 0.1])
    controller = make_controller(name, UNCLAMPED, tools=["dremel"])
    controller.reset(np.zeros((1, 7)))
    state = model.robot_state(q, dq)
    reference = TaskReference.zeros(1)
    reference.position[0] = state.site_pos[0] + np.array([0.01, -0.02, 0.01])
    reference.rotation[0] = state.site_mat[0].reshape(3, 3)
    tau = controller.compute(state, reference)[0]
    J, M = model.jacobian(q), model.mass_matrix(q)
    A = J @ np.linalg.solve(M, J.T)
    eigenvalues = np.linalg.eigvalsh(A)
    assert eigenvalues.min() > LAMBDA_RCOND * eigenvalues.max()  # nothing dropped: the inverse is exact
    null_part = tau - model.nonlinear_effects(q, dq) - J.T @ controller.wrench[0]
    leak = J @ np.linalg.solve(M, null_part)  # the tool acceleration it causes, m/s^2 and rad/s^2
    assert np.linalg.norm(null_part) > 0.05  # there is a posture torque to project (N m)
    assert np.abs(leak).max() < 1e-9 * np.linalg.cond(A) * np.abs(np.linalg.solve(M, null_part)).max()


def _settled_env(controller: str) -> TeleCoopEnv:
    env = unwrap(gym.make("TeleCoop/ViaPointReach-v0", controller=controller, joint_friction=False, reset_noise_scale=0.0), TeleCoopEnv)
    env.reset(seed=0)
    env._simulate(4000)
    return env


@pytest.mark.parametrize("name", ["osc", "osc_robosuite"])
def test_zero_steady_state_error_on_frictionless_joints(name: str) -> None:
    """The regularised inertia left 1.5 mm of posture torque in the task (DrillWood); the
    exact projection leaves none."""
    env = _settled_env(name)
    assert np.abs(env.controller.error).max() < 1e-6
    env.close()


def _push_displacement(env: TeleCoopEnv, axis: int) -> np.ndarray:
    """The left TCP's static displacement (m) under 1 N along ``axis`` at the TCP."""
    start = env.tool_pose(0)[0].copy()
    body = env.model.site_bodyid[env.robot.state.site_index[0]]
    force = np.zeros(3)
    force[axis] = 1.0
    env.data.qfrc_applied[:] = 0.0
    mujoco.mj_applyFT(env.model, env.data, force, np.zeros(3), start, body, env.data.qfrc_applied)
    env._simulate(8000)
    displacement = env.tool_pose(0)[0] - start
    env.data.qfrc_applied[:] = 0.0
    env._simulate(8000)
    return displacement


def test_compliance_matched_osc_is_as_stiff_as_the_ic_along_each_pushed_axis() -> None:
    """Under the same 1 N push at the posture, the same static displacement along the push
    as the IC's within 10 % (about 1 cm: 100 N/m), along x and z."""
    displacement = {}
    for name in ("ic", "osc"):
        env = _settled_env(name)
        displacement[name] = [_push_displacement(env, axis)[axis] for axis in (0, 2)]
        env.close()
    np.testing.assert_allclose(displacement["osc"], displacement["ic"], rtol=0.1)
    np.testing.assert_allclose(displacement["ic"], 0.01, rtol=0.1)


def test_a_step_is_answered_as_a_critically_damped_unit_mass_with_the_matched_stiffness() -> None:
    """Frictionless joints, no contact: a 1 cm step of the left arm's set-point along x is
    followed as ``e(t) = e0 (1 + w t) exp(-w t)``, ``w = sqrt(k_p)``, ``k_p = K_zeta
    (J M^-1 J^T)_xx(q0)``, to 0.1 mm; y and z hardly move (inertia shaping decouples them)."""
    env = _settled_env("osc")
    position, rotation = env.trajectory.goal_position.copy(), env.trajectory.goal_rotation.copy()
    position[0, 0] += 0.01
    env.trajectory.reset(env.data.time, position, rotation)  # a step: the reference holds the new pose
    samples = []
    for _ in range(150):
        env._simulate(10)
        samples.append(env.controller.error[0].copy())
    errors = np.array(samples)
    assert isinstance(env.controller, OperationalSpaceController)
    gains = env.controller.gains[0]
    k_zeta = ControllerParams().gains.axes[0].k_zeta
    mobility = posture_inverse_inertia(ControllerParams(), ["hand"])[0, 0, 0]
    assert gains[GAIN_KP, 0] == pytest.approx(k_zeta * mobility)
    assert gains[GAIN_KD, 0] == pytest.approx(2.0 * OSC_DAMPING_RATIO * np.sqrt(gains[GAIN_KP, 0]))
    omega = np.sqrt(gains[GAIN_KP, 0])
    t = 0.01 * np.arange(1, 151)
    ideal = 0.01 * (1.0 + omega * t) * np.exp(-omega * t)
    np.testing.assert_allclose(errors[:, 0], ideal, atol=1e-4)
    assert np.all(errors[:, 0] > 0.0)  # no overshoot: critically damped
    assert np.abs(errors[:, 1:3]).max() < 1e-4  # 1 % of the step
    env.close()


def test_the_robosuite_setting_is_osc_pose_defaults() -> None:
    controller = make_controller("osc_robosuite", n_arms=2, tools=["dremel", "pad"])
    assert isinstance(controller, RobosuiteOperationalSpaceController)
    np.testing.assert_array_equal(controller.gains[:, GAIN_KP], ROBOSUITE_KP)
    np.testing.assert_allclose(controller.gains[:, GAIN_KD], 2.0 * np.sqrt(ROBOSUITE_KP))
    assert controller.uncouple_position_orientation and controller.null_space_mass_weighted


def test_osc_needs_the_tools() -> None:
    for name in ("osc", "osc_robosuite"):
        with pytest.raises(ValueError, match="needs the tool"):
            make_controller(name, n_arms=2, tools=["hand"])


def test_the_thresholded_inverse_is_the_pseudo_inverse_and_drops_what_is_below_rcond() -> None:
    """Jacobi's eigen-decomposition against numpy's on random SPD matrices, 6x6 and 3x3;
    a direction below rcond times the largest eigenvalue is dropped."""
    rng = np.random.default_rng(0)
    for n in (6, 3):
        for _ in range(20):
            B = rng.normal(size=(n, n))
            A = B @ B.T + 1e-3 * np.eye(n)
            out, V = np.empty((n, n)), np.empty((n, n))
            assert thresholded_inverse(A.copy(), V, out, n, 1e-12) == 0
            np.testing.assert_allclose(out, np.linalg.inv(A), rtol=1e-9, atol=1e-9 * np.abs(np.linalg.inv(A)).max())
    u = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    A = u @ np.diag([1e-9, 0.1, 1.0, 2.0, 5.0, 100.0]) @ u.T
    out, V = np.empty((6, 6)), np.empty((6, 6))
    assert thresholded_inverse(A.copy(), V, out, 6, 1e-6) == 1
    np.testing.assert_allclose(out, u @ np.diag([0.0, 10.0, 1.0, 0.5, 0.2, 0.01]) @ u.T, atol=1e-9)


def test_the_warm_started_inverse_follows_a_changing_matrix_as_the_cold_one_does() -> None:
    """Along a slowly turning and stretching SPD matrix (6x6 and 3x3), and through a
    direction that drops below rcond and comes back, the inverse started from the last
    call's eigenbasis is the cold one's to round-off, keeps its input, and its basis stays
    orthonormal."""
    rng = np.random.default_rng(1)
    for n in (6, 3):
        skew = rng.normal(size=(n, n))
        skew = 0.01 * (skew - skew.T)
        u = np.linalg.qr(rng.normal(size=(n, n)))[0]
        basis, B, V, warm = np.eye(n), np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
        cold, W = np.empty((n, n)), np.empty((n, n))
        for k in range(300):
            u = u @ (np.eye(n) + skew)  # a small turn per call, re-orthonormalised
            u = np.linalg.qr(u)[0]
            values = np.linspace(1.0, 50.0, n) * (1.0 + 0.2 * np.sin(0.05 * k))
            values[0] = 1e-9 if 100 <= k < 150 else values[0]  # a singular spell
            A = u @ np.diag(values) @ u.T
            A = 0.5 * (A + A.T)
            kept = A.copy()
            dropped = tracked_thresholded_inverse(A, basis, B, V, warm, n, 1e-6)
            np.testing.assert_array_equal(A, kept)
            assert dropped == thresholded_inverse(A.copy(), W, cold, n, 1e-6) == (1 if 100 <= k < 150 else 0)
            np.testing.assert_allclose(warm, cold, rtol=0.0, atol=1e-11 * np.abs(cold).max())
            np.testing.assert_allclose(basis.T @ basis, np.eye(n), atol=1e-14)
