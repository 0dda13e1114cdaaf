"""The goal-conditioned view of a task with a goal: its rewards are the task's own
distances and tolerances, computed from the two goals alone (so a relabelled goal gets the
reward it would have had), and its observation never holds a second copy of the goal."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import telecoop_envs
from controllers.so3 import orientation_error, rotvec_to_matrix
from scripted_operators.registry import scripted_operator
from telecoop_envs.goal_conditioned import GoalConditioned, relative_angle

REACH = "TeleCoop/ViaPointReach-v1"


def test_the_relative_angle_is_the_angle_of_the_orientation_error_on_a_batch() -> None:
    rng = np.random.default_rng(0)
    a, d = rng.uniform(-1.5, 1.5, (50, 3)), rng.uniform(-1.5, 1.5, (50, 3))
    d[0] = a[0]  # no angle
    d[1] = a[1] + 1e-10  # next to none: the small-angle series
    a[2] = 0.0
    expected = [np.linalg.norm(orientation_error(rotvec_to_matrix(di), rotvec_to_matrix(ai))) for ai, di in zip(a, d, strict=True)]
    np.testing.assert_allclose(relative_angle(a, d), expected, atol=1e-7)
    assert relative_angle(a[0], d[0]) == pytest.approx(0.0, abs=1e-7)


def test_the_goal_rewards_are_the_tasks_distance_terms_and_its_tolerances_at_every_step() -> None:
    env = GoalConditioned(gym.make(REACH), reward="dense")
    operator = scripted_operator(REACH, env.env)
    flat, _ = env.env.reset(seed=3)
    split, task = env.goal_split, env.unwrapped
    assert isinstance(task, telecoop_envs.ViaPointReachEnv)
    within = 0
    for _ in range(200):
        flat, _, terminated, truncated, info = env.env.step(operator.act(flat))
        goals = split.split(flat)
        dense = env.compute_reward(goals["achieved_goal"], goals["desired_goal"], info)
        assert dense == pytest.approx(info["reward_position"] + info["reward_rotation"], abs=1e-12)
        sparse = split.spec.compute_reward(goals["achieved_goal"], goals["desired_goal"], "sparse")
        assert sparse == (0.0 if task.within_tolerance() else -1.0)
        within += int(sparse == 0.0)
        if terminated or truncated:
            break
    assert 10 < within < 190  # the episode has steps of both kinds, so both branches were checked
    env.close()


def test_compute_reward_is_vectorised_and_a_goal_reached_later_rewards_as_met() -> None:
    env = GoalConditioned(gym.make(REACH), reward="sparse")
    observation, _ = env.reset(seed=0)
    achieved, desired = observation["achieved_goal"], observation["desired_goal"]
    batch_a, batch_d = np.stack([achieved, achieved, achieved]), np.stack([desired, achieved, achieved + 0.02])
    rewards = env.compute_reward(batch_a, batch_d, [{}] * 3)
    assert rewards.shape == (3,)
    np.testing.assert_array_equal(rewards, [env.compute_reward(a, d, {}) for a, d in zip(batch_a, batch_d, strict=True)])
    assert rewards.tolist() == [-1.0, 0.0, -1.0]  # the start is 5-40 cm off its target; 2 cm along every axis is off too
    env.close()


def test_the_observation_carries_the_goal_once_and_both_goals_come_from_the_observed_fields() -> None:
    env = GoalConditioned(gym.make(REACH, delay=0.25), reward="sparse")
    check_env(env, skip_render_check=True)
    observation, _ = env.reset(seed=1)
    layout = telecoop_envs.unwrap(env, telecoop_envs.ViaPointReachEnv).observation_layout
    assert observation["observation"].shape == (layout.size - 12,)
    flat, _ = env.env.reset(seed=1)  # the same episode's flat observation: the goals are its fields
    fields = layout.unpack(flat)
    np.testing.assert_array_equal(
        observation["desired_goal"], np.concatenate([fields[f"{a}/target_{k}"] for a in ("left", "right") for k in ("pos", "rot")])
    )
    np.testing.assert_array_equal(
        observation["achieved_goal"], np.concatenate([fields[f"{a}/tcp_{k}"] for a in ("left", "right") for k in ("pos", "rot")])
    )
    _, reward, _, _, info = env.step(np.zeros(14, dtype=np.float32))
    assert reward == -1.0 and "task_reward" in info and "reward_position" in info
    env.close()


def test_a_task_without_a_goal_an_unknown_reward_and_a_dict_observation_are_refused() -> None:
    with pytest.raises(ValueError, match="has no goal"):
        GoalConditioned(gym.make("TeleCoop/DrillWood-v1"))
    with pytest.raises(ValueError, match="unknown goal reward 'shaped'"):
        GoalConditioned(gym.make(REACH), reward="shaped")
    with pytest.raises(ValueError, match='obs_mode="flat"'):
        GoalConditioned(gym.make(REACH, obs_mode="dict"))
