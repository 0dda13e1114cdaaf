"""``action_mode="via_point_impedance"``: the stiffness and damping ratio an operator commands."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import telecoop_envs  # noqa: F401  (registers the environments)
from controllers import ControllerParams, EnergyTankParams, FICAxisParams, TaskSpaceGains, make_controller
from controllers.fic import AXIS_BETA, AXIS_K_ZETA
from controllers.params import PANDA_HOME, ImpedanceRange
from controllers.robot_model import PandaModel
from controllers.so3 import rotvec_to_matrix
from controllers.state import TaskReference
from telecoop_envs import TeleCoopEnv, unwrap
from telecoop_envs.teleop.impedance_actions import IMPEDANCE_ACTION_SIZE, ImpedanceActionMap
from telecoop_envs.teleop.via_point_actions import ARM_ACTION_SIZE

ENV_ID = "TeleCoop/ViaPointReach-v0"


def test_the_map_is_logarithmic_in_stiffness_and_centred_on_the_authors_gains() -> None:
    r = ImpedanceRange()
    m = ImpedanceActionMap(r)
    numbers = np.array([[0.0] * 12, [-1.0] * 6 + [-1.0] * 6, [1.0] * 6 + [1.0] * 6, [0.5] * 6 + [0.2] * 6])
    stiffness, zeta = m.decode(numbers)
    np.testing.assert_allclose(stiffness[0], [100.0, 100.0, 100.0, 5.0, 5.0, 5.0])
    np.testing.assert_allclose(stiffness[1], r.stiffness_low)
    np.testing.assert_allclose(stiffness[2], r.stiffness_high)
    np.testing.assert_allclose(zeta[1], r.damping_ratio_low)
    np.testing.assert_allclose(zeta[2], r.damping_ratio_high)
    np.testing.assert_allclose(m.encode(stiffness, zeta), numbers, atol=1e-12)


def _env(controller: str, **kwargs):
    env = gym.make(ENV_ID, controller=controller, action_mode="via_point_impedance", **kwargs)
    return env, unwrap(env, TeleCoopEnv)


def _action(u: TeleCoopEnv, numbers: np.ndarray) -> np.ndarray:
    """Hold both arms' set-points and ask each arm for the given 12 impedance numbers."""
    hold = u.action_map.encode(u.trajectory.goal_position, u.trajectory.goal_rotation, u.tool_command)
    action = hold.reshape(u.n_arms, ARM_ACTION_SIZE + IMPEDANCE_ACTION_SIZE)
    action[:, ARM_ACTION_SIZE:] = numbers
    return action.ravel()


@pytest.mark.parametrize("controller", ["fic", "ic", "osc", "vic_tank"])
def test_commanded_impedance_reaches_the_controller_after_the_channel_delay_and_resets(controller: str) -> None:
    """Over a 0.25 s channel the commanded stiffness and damping ratio take effect when the
    via-points arrive, not before; every reset restores the configured impedance."""
    env, u = _env(controller, delay=0.25)
    env.reset(seed=0)
    configured_k, configured_d = u.controller.stiffness.copy(), u.controller.damping.copy()
    numbers = np.tile(np.r_[np.full(6, 1.0), np.full(6, 1.0)], (2, 1))  # the stiffest, most damped
    env.step(_action(u, numbers))  # 0.1 s: still in flight
    np.testing.assert_array_equal(u.controller.stiffness, configured_k)
    env.step(_action(u, numbers))
    env.step(_action(u, numbers))  # 0.3 s: arrived
    r = u.controller.params.impedance
    np.testing.assert_allclose(u.controller.stiffness, np.tile(r.stiffness_high, (2, 1)))
    inertia = u.controller.posture_apparent_mass()
    expected = 2.0 * r.damping_ratio_high * np.sqrt(np.array(r.stiffness_high) * inertia)
    np.testing.assert_allclose(u.controller.damping, np.stack([np.diag(row) for row in expected]))
    axis = u.controller._axis[0]
    p = ControllerParams().gains.axes[0]
    assert axis[AXIS_BETA, 0] == pytest.approx(np.log(p.f_max / p.x_b - axis[AXIS_K_ZETA, 0]) / p.x_b**2)  # beta follows K_zeta
    env.reset(seed=1)
    np.testing.assert_array_equal(u.controller.stiffness, configured_k)
    np.testing.assert_array_equal(u.controller.damping, configured_d)
    env.close()


def test_under_the_vic_the_commanded_stiffness_is_paid_by_the_tank() -> None:
    """With via_point_impedance the VIC's constant part is the range's lowest stiffness:
    with its tank at the floor, an arm at rest 2 cm and 0.2 rad off its set-point meets
    that stiffness, not the commanded one; with a full tank it meets the commanded one
    (the FIC's divergence at K_zeta = 300 N/m, within 2 % at 2 cm)."""
    pm = PandaModel("hand")
    q = np.r_[PANDA_HOME, 0.02, 0.02]
    position, rotation = pm.tool_pose(q)
    ref = TaskReference.zeros(1)
    ref.position[0] = position + np.array([0.02, -0.02, 0.02])
    ref.rotation[0] = rotvec_to_matrix(np.array([0.2, 0.0, -0.2])) @ rotation
    r = ImpedanceRange()
    wrench = {}
    for label, initial in (("empty", 0.01), ("full", 1.0)):
        tank = EnergyTankParams(bound=1.0, floor=0.01, initial=initial)
        controller = make_controller("vic_tank", ControllerParams(tank=tank), n_arms=1, tools=["hand"])
        controller.reset(np.zeros((1, 7)))
        controller.set_impedance(0, np.array(r.stiffness_high), np.full(6, 0.5))
        controller.compute(pm.robot_state(q, np.zeros(9)), ref)
        wrench[label], error = controller.wrench[0].copy(), controller.error[0].copy()
    np.testing.assert_allclose(wrench["empty"], np.array(r.stiffness_low) * error, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(wrench["full"][:3], np.array(r.stiffness_high[:3]) * error[:3], rtol=0.02)


def test_impedance_outside_the_validated_range_is_refused() -> None:
    controller = make_controller("ic", n_arms=1, tools=["hand"])
    with pytest.raises(ValueError, match="outside the validated range"):
        controller.set_impedance(0, np.full(6, 1000.0), np.full(6, 0.5))
    with pytest.raises(ValueError, match="outside the validated range"):
        controller.set_impedance(0, np.array([100.0] * 3 + [5.0] * 3), np.full(6, 3.0))
    with pytest.raises(ValueError, match="6 finite values"):
        controller.set_impedance(0, np.full(5, 100.0), np.full(6, 0.5))
    with pytest.raises(ValueError, match="without the arms' tools"):
        make_controller("ic", n_arms=1).set_impedance(0, np.array([100.0] * 3 + [5.0] * 3), np.full(6, 0.5))
    with pytest.raises(ValueError, match="below F_max/x_b - 1"):  # the FIC's beta would not be positive
        soft_saturation = FICAxisParams(k_zeta=100.0, x_b=0.05, f_max=10.0)  # F_max/x_b - 1 = 199 N/m
        axes = (soft_saturation,) * 3 + ControllerParams().gains.axes[3:]
        gym.make(ENV_ID, action_mode="via_point_impedance", controller_params=ControllerParams(gains=TaskSpaceGains(axes=axes)))
    with pytest.raises(ValueError, match="exceeds stiffness_high"):
        ImpedanceRange(stiffness_low=(400.0,) * 6)


@pytest.mark.parametrize("controller", ["fic", "vic_tank"])
def test_check_env_and_determinism_with_impedance_actions(controller: str) -> None:
    env, _ = _env(controller)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
    rollouts = []
    for _ in range(2):
        env, _ = _env(controller)
        env.action_space.seed(5)
        obs, _ = env.reset(seed=5)
        observations = [obs]
        for _ in range(20):
            obs, _, _, _, info = env.step(env.action_space.sample())
            assert info["failure"] is None
            observations.append(obs)
        rollouts.append(np.array(observations))
        env.close()
    np.testing.assert_array_equal(rollouts[0], rollouts[1])
