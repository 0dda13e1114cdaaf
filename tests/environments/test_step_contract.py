"""The step's contract (the base env's docstring): the step-end wrench is measured once
before any readout, so reward, info and observation agree whatever order they are built
in; info has the same keys on every step, a diverged one included; and
``render_mode="human"`` shows every step from ``step`` and ``reset``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401
from scripted_operators import DrillingOperator
from telecoop_envs import DrillingEnv, unwrap
from telecoop_envs.env import TeleCoopEnv


def _key_tree(info: dict[str, Any]) -> dict[str, Any]:
    return {k: _key_tree(v) if isinstance(v, dict) else None for k, v in info.items()}


def _floats(info: dict[str, Any]) -> list[float]:
    values: list[float] = []
    for value in info.values():
        if isinstance(value, dict):
            values += _floats(value)
        elif isinstance(value, float | np.floating):
            values.append(float(value))
        elif isinstance(value, np.ndarray) and np.issubdtype(value.dtype, np.floating):
            values += value.ravel().tolist()
    return values


class ThrustInAfterStep(DrillingEnv):
    """A drilling task that reads the thrust in ``after_step``, before the observation."""

    def after_step(self) -> None:
        super().after_step()
        self.thrust_in_after_step = self.thrust_and_lateral_force()


@pytest.mark.slow
def test_the_step_wrench_is_read_once_before_every_readout() -> None:
    env = gym.wrappers.TimeLimit(ThrustInAfterStep(material="wood"), 400)
    task = unwrap(env, ThrustInAfterStep)
    operator = DrillingOperator(env)
    observation, _ = env.reset(seed=0)
    thrusts = []
    for _ in range(250):  # the scripted operator drills: a wrench worth reading
        observation, _, _, _, info = env.step(operator.act(observation))
        thrusts.append(info["thrust"])
        assert task.thrust_in_after_step == (info["thrust"], info["lateral_force"])
    assert max(thrusts) > 1.0  # N: the readouts above were of a loaded tool
    wrench = task.step_wrench(0)
    np.testing.assert_array_equal(wrench, task.flange_sensors.measure()[0])  # the sensors at the step's end
    np.testing.assert_array_equal(wrench, info["left"]["flange_wrench"])
    np.testing.assert_array_equal(wrench, task.observation_layout.get(observation, "left/flange_wrench"))
    with pytest.raises(ValueError, match="read-only"):
        wrench[0] = 0.0
    env.close()


def _diverge(env: gym.Env) -> tuple[dict[str, Any], dict[str, Any], float, bool]:
    """A sound step's info, then a diverged step's info, reward and truncation."""
    task = unwrap(env, TeleCoopEnv)
    env.reset(seed=0)
    _, _, _, _, sound = env.step(np.zeros(env.action_space.shape))
    qvel = task.data.qvel.copy()
    qvel[task.arms[0].dof_index[1]] = 60.0  # rad/s: far past the joint's limit
    task.set_state(task.data.qpos.copy(), qvel)
    _, reward, _, truncated, diverged = env.step(np.zeros(env.action_space.shape))
    return sound, diverged, float(reward), truncated


@pytest.mark.parametrize(
    ("env_id", "action_mode"),
    [("TeleCoop/ViaPointReach-v1", "via_point"), ("TeleCoop/DrillWood-v1", "haptic"), ("TeleCoop/HumanHeldDrill-v1", "via_point")],
)
def test_a_diverged_step_has_every_key_of_a_sound_step_and_no_data(env_id: str, action_mode: str) -> None:
    env = gym.make(env_id, action_mode=action_mode)
    sound, diverged, reward, truncated = _diverge(env)
    assert _key_tree(diverged) == _key_tree(sound)
    assert (sound["diverged"], sound["failure"]) == (False, None)
    assert diverged["diverged"] and "joint" in diverged["failure"] and truncated and reward == 0.0
    assert not diverged["is_success"]
    assert diverged["time"] > sound["time"]
    assert np.all(np.isnan(_floats({k: v for k, v in diverged.items() if k != "time"})))
    assert np.all(np.isnan([v for k, v in diverged.items() if k.startswith("reward_")]))
    env.close()


class CountingRenderer:
    def __init__(self) -> None:
        self.calls = 0

    def render(self) -> None:
        self.calls += 1

    def close(self) -> None:
        pass


def test_human_render_mode_shows_every_step_from_step_and_reset() -> None:
    """Counted on a stand-in for the viewer (no display needed): one frame at the reset
    and one per step, with no ``render()`` call from the caller."""
    env = gym.make("TeleCoop/ViaPointReach-v1", render_mode="human")
    task = unwrap(env, TeleCoopEnv)
    viewer = CountingRenderer()
    task._renderer = viewer  # type: ignore[assignment]
    env.reset(seed=0)
    for _ in range(3):
        env.step(env.action_space.sample())
    assert viewer.calls == 4
    env.close()
