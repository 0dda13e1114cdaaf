"""Reward values against their definitions, computed independently from the env's state."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from controllers.so3 import orientation_error
from scripted_operators import DrillingOperator, PointingReachOperator, ViaPointReachOperator
from telecoop_envs import DrillingEnv, ViaPointReachEnv, unwrap


def test_reach_reward_is_minus_distance_and_weighted_angle() -> None:
    env = gym.make("TeleCoop/ViaPointReach-v0", position_cost_weight=1.0, rotation_cost_weight=0.1)
    task = unwrap(env, ViaPointReachEnv)
    operator = ViaPointReachOperator(env)
    obs, _ = env.reset(seed=4)
    rewards: list[float] = []
    for _ in range(30):
        obs, reward, _, _, info = env.step(operator.act(obs))
        distance = angle = 0.0
        for i, arm in enumerate(task.arms):
            site = arm.tcp_site
            distance += float(np.linalg.norm(task.target_position[i] - task.data.site_xpos[site]))
            angle += float(np.linalg.norm(orientation_error(task.target_rotation[i], task.data.site_xmat[site].reshape(3, 3))))
        assert reward == pytest.approx(-(distance + 0.1 * angle), rel=1e-12, abs=1e-12)
        assert info["reward_position"] == pytest.approx(-distance, rel=1e-12)
        assert info["reward_rotation"] == pytest.approx(-0.1 * angle, rel=1e-12)
        rewards.append(float(reward))
    # tracking the targets pays: the reward rises as the arms arrive
    assert rewards[-1] > rewards[0] and rewards[-1] < 0.0
    env.close()


def test_reach_reward_weights_are_kwargs() -> None:
    env = gym.make("TeleCoop/ViaPointReach-v0", position_cost_weight=2.0, rotation_cost_weight=0.0)
    env.reset(seed=4)
    _, reward, _, _, info = env.step(env.action_space.sample() * 0.0)
    assert info["reward_rotation"] == 0.0 and reward == pytest.approx(info["reward_position"])
    with pytest.raises(ValueError, match="position_cost_weight must be finite and >= 0"):
        gym.make("TeleCoop/ViaPointReach-v0", position_cost_weight=-1.0)
    env.close()


def _placing_episode(operator_class: type[ViaPointReachOperator], **kwargs: Any) -> tuple[list[dict], float, float]:
    """One ViaPointReach-v1 episode (seed 4) with the placing potential on: every step's
    info, and the potential after the reset and at the end."""
    env = gym.make("TeleCoop/ViaPointReach-v1", placing_weight=2.0, **kwargs)
    task = unwrap(env, ViaPointReachEnv)
    operator = operator_class(env)
    obs, _ = env.reset(seed=4)
    first = task.stage_potentials()["placing"]
    infos, done = [], False
    while not done:
        obs, reward, terminated, truncated, info = env.step(operator.act(obs))
        assert reward == pytest.approx(sum(v for k, v in info.items() if k.startswith("reward_")), abs=1e-12)
        infos.append(info)
        done = terminated or truncated
    last = task.stage_potentials()["placing"]
    env.close()
    return infos, first, last


def test_the_placing_and_set_point_terms_are_the_set_points_cost_as_a_potential_and_per_step() -> None:
    infos, first, last = _placing_episode(ViaPointReachOperator)
    placing = np.array([info["reward_placing"] for info in infos])
    # potential-based shaping: the terms telescope to the last potential less the first
    assert placing.sum() == pytest.approx(last - first, abs=1e-9)
    setpoint_cost = [2.0 * (np.sum(i["setpoint_error_pos"]) + 0.1 * np.sum(i["setpoint_error_rot"])) for i in infos]
    assert -setpoint_cost[-1] == pytest.approx(last, abs=1e-12)
    # the scripted operator places each set-point on its target the step after the switch:
    # the potential drops only at the switches and climbs back at once
    switches = np.flatnonzero(np.diff([i["targets_ended"] for i in infos], prepend=0))
    assert len(switches) == 4 and np.all(placing[switches] < -0.1)
    assert np.all(np.delete(placing, switches) > -1e-9)
    assert np.all(placing[switches[:-1] + 1] == pytest.approx(-placing[switches[:-1]], rel=1e-6))
    # a set-point past its target (0.3 m, clipped to the workspace box) holds a lower
    # potential than one on it between the switches, on the same targets
    pointing, _, _ = _placing_episode(PointingReachOperator)
    pointing_cost = [2.0 * (np.sum(i["setpoint_error_pos"]) + 0.1 * np.sum(i["setpoint_error_rot"])) for i in pointing]
    between = np.setdiff1d(np.arange(len(infos)), switches)
    assert np.max(np.array(setpoint_cost)[between]) < 1e-6 and np.min(np.array(pointing_cost)[between]) > 0.2
    # the set-point cost is that cost every step, on the same episode
    costed, _, _ = _placing_episode(ViaPointReachOperator, setpoint_cost_weight=3.0)
    assert [i["reward_setpoint"] for i in costed] == pytest.approx([-1.5 * c for c in setpoint_cost], abs=1e-12)
    # off by default, and a bad weight is refused
    env = gym.make("TeleCoop/ViaPointReach-v1")
    env.reset(seed=4)
    assert not {"reward_placing", "reward_setpoint"} & set(env.step(env.action_space.sample())[4])
    env.close()
    with pytest.raises(ValueError, match="placing_weight must be finite and >= 0"):
        gym.make("TeleCoop/ViaPointReach-v1", placing_weight=-1.0)
    with pytest.raises(ValueError, match="setpoint_cost_weight must be finite and >= 0"):
        gym.make("TeleCoop/ViaPointReach-v1", setpoint_cost_weight=-1.0)


def test_drilling_reward_terms_follow_their_definitions() -> None:
    """Each step's terms from the info the step reports: depth gained at the target (1 per
    mm in full within the tolerance), lateral error, thrust above 20 N, tilt in contact."""
    env = gym.make("TeleCoop/DrillWood-v0", targets=(2,), fixture="clamp")
    task = unwrap(env, DrillingEnv)
    operator = DrillingOperator(env)
    obs, info = env.reset(seed=0)
    previous_depth, depth_reward, steps_in_contact = 0.0, 0.0, 0
    for _ in range(250):
        obs, reward, terminated, truncated, info = env.step(operator.act(obs))
        error = 1e-3 * np.hypot(info["hole_error_x_mm"], info["hole_error_y_mm"])
        weight = np.clip((3.0 - error / task.lateral_tolerance) / 2.0, 0.0, 1.0)
        stats = info["drilling"]
        expected = {
            "reward_depth": 1000.0 * max(0.0, info["hole_depth"] - previous_depth) * weight,
            "reward_lateral": -100.0 * error,
            "reward_thrust": -0.05 * max(0.0, stats["peak_thrust"] - 20.0),
            "reward_tilt": -1.0 * info["tool_inclination"] if stats["contact_fraction"] > 0.0 else 0.0,
        }
        for name, value in expected.items():
            assert info[name] == pytest.approx(value, rel=1e-9, abs=1e-12), name
        assert reward == pytest.approx(sum(expected.values()), rel=1e-9, abs=1e-12)
        previous_depth = info["hole_depth"]
        depth_reward += info["reward_depth"]
        steps_in_contact += stats["contact_fraction"] > 0.0
        if terminated or truncated:
            break
    assert terminated, "the scripted operator finishes the hole"
    assert steps_in_contact > 10
    # drilling at the target pays about 1 per mm (the hole is well within the tolerance)
    assert depth_reward == pytest.approx(1000.0 * info["hole_depth"], rel=0.05)
    assert depth_reward > 9.0
    env.close()


def test_a_diverged_step_pays_nothing_and_reports_why() -> None:
    env = gym.make("TeleCoop/ViaPointReach-v0")
    task = unwrap(env, ViaPointReachEnv)
    env.reset(seed=0)
    qvel = task.data.qvel.copy()
    qvel[task.arms[0].dof_index[1]] = 60.0  # rad/s: far past the joint's limit
    task.set_state(task.data.qpos.copy(), qvel)
    _, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    assert reward == 0.0 and truncated and not terminated
    assert info["diverged"] and "joint" in info["failure"]
    assert np.all(np.isnan([v for k, v in info.items() if k.startswith("reward_")]))  # the terms of every step, none of them data
    env.close()
