"""A stable-baselines3 operator trains, saves, loads and acts (needs the train extra)."""

from __future__ import annotations

import importlib.util

import gymnasium as gym
import numpy as np
import pytest

from learned_operators import PolicyOperator
from learned_operators.policy_operator import algorithm_class
from learned_operators.train import train

needs_sb3 = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None, reason="the train extra is not installed")


@needs_sb3
def test_train_save_load_act(tmp_path) -> None:
    path = train("TeleCoop/ViaPointReach-v0", "fic", "ppo", timesteps=128, out=tmp_path)
    operator = PolicyOperator.load(path, "ppo")
    env = gym.make("TeleCoop/ViaPointReach-v0")
    obs, _ = env.reset(seed=0)
    action = operator.act(obs)
    assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0 + 1e-6)
    env.step(np.clip(action, -1.0, 1.0))
    env.close()


def test_unknown_algorithm_raises() -> None:
    with pytest.raises(ValueError, match="unknown algorithm 'dqn'"):
        algorithm_class("dqn")
