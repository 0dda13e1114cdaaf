"""Operational-space control: the response it shapes, and its construction."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from controllers import ControllerParams, OperationalSpaceController, make_controller
from controllers.impedance import posture_task_space_inertia
from controllers.operational_space import GAIN_KD, GAIN_KP, INERTIA_REGULARISATION, OSC_DAMPING_RATIO
from telecoop_envs import TeleCoopEnv, unwrap


def test_a_step_is_answered_as_a_critically_damped_unit_mass_with_the_commanded_stiffness() -> None:
    """Frictionless joints, no contact: a 1 cm step of the left arm's set-point along x is
    followed as ``e(t) = e0 (1 + w t) exp(-w t)``, ``w = sqrt(k_p)``, ``k_p = K_zeta / Lambda_xx(q0)``,
    to 0.1 mm (the inertia's regularisation makes the response up to 1 % slower); the other
    axes do not move (inertia shaping decouples them)."""
    env = unwrap(gym.make("TeleCoop/ViaPointReach-v0", controller="osc", joint_friction=False, reset_noise_scale=0.0), TeleCoopEnv)
    env.reset(seed=0)
    env._simulate(2000)  # settle at the home posture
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
    inertia = posture_task_space_inertia(ControllerParams(), ["hand"], INERTIA_REGULARISATION)[0, 0]
    assert gains[GAIN_KP, 0] == pytest.approx(k_zeta / inertia)  # as stiff as the IC at the posture
    assert gains[GAIN_KD, 0] == pytest.approx(2.0 * OSC_DAMPING_RATIO * np.sqrt(gains[GAIN_KP, 0]))
    omega = np.sqrt(gains[GAIN_KP, 0])
    t = 0.01 * np.arange(1, 151)
    ideal = 0.01 * (1.0 + omega * t) * np.exp(-omega * t)
    np.testing.assert_allclose(errors[:, 0], ideal, atol=1e-4)
    assert np.all(errors[:, 0] > 0.0)  # no overshoot: critically damped
    assert np.abs(errors[:, 1:3]).max() < 5e-5
    env.close()


def test_osc_needs_the_tools() -> None:
    with pytest.raises(ValueError, match="needs the tool"):
        make_controller("osc", n_arms=2, tools=["hand"])
