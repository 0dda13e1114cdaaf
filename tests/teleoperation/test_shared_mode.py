"""``action_mode="shared"``: one fixed action space, the master's arm switched between the
master and its via-points inside an episode without a set-point jump."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from controllers.params import PANDA_TORQUE_RATE_LIMIT
from scripted_operators import CarryOperator
from telecoop_envs.teleop.haptic_coupling import HAPTIC_ARM_ACTION_SIZE

HAND_STILL_PRESSED = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0])  # centred, grasp pressed, tool off


def _desired(task: Any) -> np.ndarray:
    """The master's arm's desired position now (its controller's reference), m."""
    reference = task.trajectory.evaluate(task.data.time)
    task.link.override_reference(reference)
    return reference.position[task.link.haptic.arm_index].copy()


def test_the_action_space_holds_both_commands_and_a_selector() -> None:
    env = gym.make("TeleCoop/ViaPointReach-v0", action_mode="shared")
    assert env.action_space.shape == (HAPTIC_ARM_ACTION_SIZE + 14 + 1,)
    env.close()


@pytest.mark.slow
def test_switching_sources_moves_no_set_point_and_keeps_the_torque_rate() -> None:
    """Every 0.3 s the left arm is switched between the master (the hand moving it) and its
    via-points (asking for another pose): per 1 ms tick the desired position moves at most
    what the path speed limit allows (0.25 m/s, with margin: 0.5 mm) and no joint torque
    changes by more than the Panda's rate limit (1 N m per tick)."""
    env = gym.make("TeleCoop/ViaPointReach-v0", action_mode="shared", frame_skip=1, max_episode_steps=10_000)
    task: Any = env.unwrapped
    _obs, _ = env.reset(seed=0)
    via = np.zeros(14, dtype=np.float32)
    via[:3] = (0.5, -0.5, 0.2)  # the left arm's via-point: a pose away from where the master takes it
    previous, torque = _desired(task), task.controller.torque.copy()
    jumps, torque_steps, switches, sources = [], [], 0, []
    for tick in range(1800):
        master = (tick // 300) % 2 == 1
        hand = HAND_STILL_PRESSED.copy()
        hand[0] = 0.5 * np.sin(2.0 * np.pi * tick / 1000.0)  # the hand moves the master
        _, _, _, truncated, info = env.step(np.concatenate([hand, via, [1.0 if master else -1.0]]).astype(np.float32))
        assert not truncated and info["failure"] is None
        desired = _desired(task)
        jumps.append(float(np.linalg.norm(desired - previous)))
        torque_steps.append(float(np.max(np.abs(task.controller.torque - torque))))
        previous, torque = desired, task.controller.torque.copy()
        sources.append(info["master"]["drives_replica"])
        switches += int(len(sources) > 1 and sources[-1] != sources[-2])
    assert switches == 5
    assert max(jumps) < 5e-4
    assert max(torque_steps) <= PANDA_TORQUE_RATE_LIMIT * 1e-3 + 1e-9
    env.close()


@pytest.mark.slow
def test_a_teleoperated_start_then_an_autonomous_carry_completes_box_loading() -> None:
    """The left arm on the master (held still) for the first 3 s, then both arms on the
    carrying operator's via-points: the box is carried, loaded with 2 kg, put back within
    2 cm of its start (the late left arm grips it off-centre: 12 mm here, against 2 mm
    with via-points throughout) and released, with no drop."""
    env = gym.make("TeleCoop/BoxLoading-v0", action_mode="shared")
    operator = CarryOperator(env)
    obs, info = env.reset(seed=0)
    while True:
        master = info["time"] < 3.0
        action = np.concatenate([HAND_STILL_PRESSED, operator.act(obs), [1.0 if master else -1.0]]).astype(np.float32)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert not info["dropped"] and info["loaded_mass"] == 2.0
    assert info["return_error"] < 0.02 and not np.any(info["squeeze_force"] > 0.0)
    env.close()
