"""Operational-space control: the null space it projects into, the stiffness it matches,
the response it shapes, and its two gain settings."""

from __future__ import annotations

import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from benchmarks.compliance import settled_env, settled_push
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


@pytest.mark.slow
@pytest.mark.parametrize("name", ["osc", "osc_robosuite"])
def test_zero_steady_state_error_on_frictionless_joints(name: str) -> None:
    """The regularised inertia left 1.5 mm of posture torque in the task (DrillWood); the
    exact projection leaves none."""
    env = settled_env(name)
    assert np.abs(env.controller.error).max() < 1e-6
    env.close()


@pytest.mark.slow
@pytest.mark.parametrize("force_n", [1.0, 10.0])
def test_compliance_matched_osc_has_the_ics_static_compliance_on_every_axis(force_n: float) -> None:
    """Under the same push at the posture, along x and along z, the settled displacement
    along the push is the IC's ``f / K_zeta`` (1 cm per N at 100 N/m) within 1 %, and
    neither controller moves the tool across the push or tilts it (a stiffness weighted by
    ``Lambda`` moved it 8.7 mm in z and tilted it 2.3 deg under 1 N along x)."""
    for name in ("ic", "osc"):
        env = settled_env(name)
        for axis in (0, 2):
            pushed = settled_push(env, axis, force_n)
            assert pushed is not None, f"{name} did not come to rest under the push"
            displacement, tilt = pushed
            assert displacement[axis] == pytest.approx(force_n / 100.0, rel=0.01), name
            across = np.delete(displacement, axis)
            assert np.abs(across).max() < 1e-3 * force_n / 10.0 + 2e-4, name
            assert tilt < np.radians(0.2), name
        env.close()


def test_a_step_is_answered_critically_damped_with_the_ics_stiffness() -> None:
    """Frictionless joints, no contact: a 1 cm step of the left arm's set-point along x is
    followed without overshoot and settled within 3 s (the stiffness is the IC's, outside
    ``Lambda``; the damping ``Lambda k_d``, ``k_d = 2 sqrt(A K)``, is critical for every
    mode of ``e'' + k_d e' + A K e = 0`` at the posture, ``A = J M^-1 J^T``)."""
    env = settled_env("osc")
    position, rotation = env.trajectory.goal_position.copy(), env.trajectory.goal_rotation.copy()
    position[0, 0] += 0.01
    env.trajectory.reset(env.data.time, position, rotation)  # a step: the reference holds the new pose
    samples = []
    for _ in range(300):
        env._simulate(10)
        samples.append(env.controller.error[0].copy())
    errors = np.array(samples)
    assert isinstance(env.controller, OperationalSpaceController)
    gains = env.controller.gains[0]
    k_zeta = ControllerParams().gains.axes[0].k_zeta
    mobility = posture_inverse_inertia(ControllerParams(), ["hand"])[0]
    assert gains[GAIN_KP, 0] == pytest.approx(k_zeta)
    kd = gains[GAIN_KD : GAIN_KD + 6]
    stiffness = np.diag([a.k_zeta for a in ControllerParams().gains.axes])
    np.testing.assert_allclose(kd @ kd, 4.0 * OSC_DAMPING_RATIO**2 * mobility @ stiffness, rtol=1e-9, atol=1e-9)
    assert errors[:, 0].min() > -0.02 * 0.01  # no overshoot beyond 2 % of the step
    assert np.linalg.norm(errors[-1, :3]) < 0.02 * 0.01  # within 2 % at 3 s (measured: 2.3 s)
    env.close()


def test_the_robosuite_setting_is_osc_pose_defaults() -> None:
    controller = make_controller("osc_robosuite", n_arms=2, tools=["dremel", "pad"])
    assert isinstance(controller, RobosuiteOperationalSpaceController)
    np.testing.assert_array_equal(controller.gains[:, GAIN_KP], ROBOSUITE_KP)
    for arm_gains in controller.gains:
        np.testing.assert_allclose(arm_gains[GAIN_KD : GAIN_KD + 6], np.diag(np.full(6, 2.0 * np.sqrt(ROBOSUITE_KP))))
    assert controller.uncouple_position_orientation and controller.null_space_mass_weighted


def test_osc_needs_the_tools() -> None:
    for name in ("osc", "osc_robosuite"):
        with pytest.raises(ValueError, match="needs the tool"):
            make_controller(name, n_arms=2, tools=["hand"])


@pytest.mark.slow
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


@pytest.mark.slow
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
