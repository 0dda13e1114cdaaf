"""The crossover-model human at the haptic master: continuous correction on the delayed
view, and what it does to the loop under delay."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from scripted_operators import CrossoverDrillingOperator, CrossoverParams, HapticDrillingOperator, RegressingCrossoverDrillingOperator
from telecoop_envs import TeleCoopEnv, unwrap


def _env(delay: float, steps: int = 3000) -> gym.Env:
    return gym.make("TeleCoop/DrillWood-v0", action_mode="haptic", frame_skip=10, targets=(2,), delay=delay, bandwidth=100.0,
                    max_episode_steps=steps)  # fmt: skip


def _hand_moves(operator_type: type, steps: int) -> list[bool]:
    """Whether the hand target moved at each step of the first ``steps`` after the grasp."""
    env = _env(0.25)
    operator = operator_type(env, seed=0)
    obs, _ = env.reset(seed=0)
    moved, previous = [], None
    for _ in range(steps):
        obs, *_ = env.step(operator.act(obs))
        hand = (operator._move.position(operator._time) if operator._move is not None else operator._hand).copy()
        if operator._grasp and previous is not None:
            moved.append(bool(np.linalg.norm(hand - previous) > 1e-9))
        previous = hand
    env.close()
    return moved


@pytest.mark.slow
def test_the_crossover_operator_corrects_every_step_where_the_waiting_one_pauses() -> None:
    """Over the first 3 s with a grasp, at 0.25 s delay: the crossover operator's hand moves
    on (nearly) every step; the waiting operator's stands still for a reaction time plus a
    round trip after each submovement."""
    crossover, waiting = _hand_moves(CrossoverDrillingOperator, 300), _hand_moves(HapticDrillingOperator, 300)
    assert np.mean(crossover) > 0.9
    assert np.mean(waiting) < 0.8


def test_it_perceives_the_view_a_reaction_time_late() -> None:
    env = _env(0.0)
    operator = CrossoverDrillingOperator(env, params=CrossoverParams(reaction_time=0.3))
    assert operator._seen.maxlen == round(0.3 / 0.01) + 1
    env.close()


@pytest.mark.slow
def test_without_delay_it_drills_and_a_rollout_is_repeatable() -> None:
    """No channel delay: the loop is stable, the hole is drilled to depth; the same seed
    gives the same hand commands."""
    depths, actions = [], []
    for _ in range(2):
        env = _env(0.0, steps=4000)
        operator = CrossoverDrillingOperator(env, seed=1)
        obs, info = env.reset(seed=1)
        trace = []
        while True:
            action = operator.act(obs)
            trace.append(action)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        depths.append(info["hole_depth"])
        actions.append(np.array(trace))
        env.close()
    assert depths[0] >= 0.01
    np.testing.assert_array_equal(actions[0], actions[1])


@pytest.mark.slow
def test_a_one_second_delay_makes_its_loop_oscillate_without_settling() -> None:
    """The fixed-gain crossover loop loses its phase margin near 0.3 s one way: at 1 s the
    tool keeps moving and never settles over the target to start the hole."""
    env = _env(1.0, steps=2500)
    operator = CrossoverDrillingOperator(env, seed=0)
    obs, info = env.reset(seed=0)
    positions = []
    while True:
        obs, _, terminated, truncated, info = env.step(operator.act(obs))
        positions.append(unwrap(env, TeleCoopEnv).tool_pose(0)[0].copy())
        if terminated or truncated:
            break
    env.close()
    late = np.array(positions[-500:])  # the last 5 s
    assert info["hole_depth"] == 0.0 and operator.phase == "approach"
    assert np.linalg.norm(np.diff(late, axis=0), axis=1).sum() > 0.05  # m travelled: still oscillating


@pytest.mark.slow
def test_crossover_regression_drills_behind_a_one_second_delay() -> None:
    """Lowering ``w_c`` to keep a 30 deg phase margin around the loop's delay (0.46 rad/s
    at 1 s one way, 1.5 rad/s without a delay) settles the loop that the fixed gain lets
    oscillate: the hole is drilled within a 60 s episode (seed 3001), where the waiting
    operator is still approaching."""
    env = gym.make("TeleCoop/DrillWood-v0", action_mode="haptic", frame_skip=10, delay=1.0, max_episode_steps=6000)
    operator = RegressingCrossoverDrillingOperator(env, seed=3001)
    assert operator.crossover_frequency == pytest.approx((0.5 * np.pi - np.radians(30.0)) / (0.25 + operator._latency))
    assert 0.4 < operator.crossover_frequency < 0.5
    obs, info = env.reset(seed=3001)
    while True:
        obs, _, terminated, truncated, info = env.step(operator.act(obs))
        if terminated or truncated:
            break
    env.close()
    assert terminated and info["is_success"], info["hole_error_x_mm"]
    assert RegressingCrossoverDrillingOperator(_env(0.0), seed=0).crossover_frequency == 1.5


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(ValueError, match="crossover_frequency"):
        CrossoverParams(crossover_frequency=0.0)
    with pytest.raises(ValueError, match="lag_time"):
        CrossoverParams(lag_time=-0.1)
    with pytest.raises(ValueError, match="phase_margin"):
        CrossoverParams(phase_margin=2.0)
    with pytest.raises(TypeError, match="CrossoverParams"):
        CrossoverDrillingOperator(_env(0.0), params={"crossover_frequency": 2.0})  # type: ignore[arg-type]
