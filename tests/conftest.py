"""Shared fixtures. Tests run on the CPU; no rendering is needed."""

from __future__ import annotations

import gymnasium as gym
import pytest

import telecoop_envs


@pytest.fixture(params=sorted(telecoop_envs.ENVIRONMENTS))
def env_id(request: pytest.FixtureRequest) -> str:
    return request.param


@pytest.fixture
def reach_env():
    env = gym.make("TeleCoop/ViaPointReach-v0")
    yield env
    env.close()
