"""The compiled tick loop gives the Python loop's rollouts bit for bit, and its plan of a
delayed channel's ticks misses nothing the replica or the operator would get."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from scripted_operators import CarryOperator
from scripted_operators.registry import scripted_operator
from telecoop_envs import unwrap
from telecoop_envs.env import TeleCoopEnv
from telecoop_envs.teleop.channel import LOST, ChannelConfig, DelayChannel
from telecoop_envs.teleop.person_at_device import MasterReading
from telecoop_envs.teleop.tick_events import feedback_samples_seen, value_change_ticks


def _rollout(
    env_id: str, tick_loop: str, steps: int, seed: int = 5, act: Callable[[gym.Env], Callable[[Any], np.ndarray]] | None = None,
    **kwargs: Any,
) -> tuple[list[np.ndarray], list[Any]]:  # fmt: skip
    """A rollout of the scripted operator (or of ``act(env)``): observations, rewards, the
    end states and infos."""
    env = gym.make(env_id, tick_loop=tick_loop, **kwargs)
    obs, _ = env.reset(seed=seed)
    policy = scripted_operator(env_id, env).act if act is None else act(env)
    arrays, infos = [obs], []
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        data = unwrap(env, TeleCoopEnv).data
        arrays += [obs, np.array([reward, data.time]), data.qpos.copy(), data.qvel.copy()]
        infos.append(info)
        if terminated or truncated:
            break
    env.close()
    return arrays, infos


def _assert_same(a: tuple[list[np.ndarray], list[Any]], b: tuple[list[np.ndarray], list[Any]]) -> None:
    assert len(a[0]) == len(b[0])
    for x, y in zip(a[0], b[0], strict=True):
        np.testing.assert_array_equal(x, y)
    assert repr(a[1]) == repr(b[1])  # every info entry, to the last digit printed


@pytest.mark.slow
def test_the_compiled_loop_is_the_python_loop_on_every_env(env_id: str) -> None:
    env = unwrap(gym.make(env_id), TeleCoopEnv)
    assert env._compiled_ticks  # the via-point mode over an ideal channel runs compiled
    env.close()
    _assert_same(_rollout(env_id, "python", 25), _rollout(env_id, "compiled", 25))


@pytest.mark.slow
@pytest.mark.parametrize(
    "channel",
    [
        {"delay": 0.25},  # the paper's delay at the 1 kHz tick rate: a feedback sample every tick
        {"delay": 0.1, "bandwidth": 100.0},
        {"delay": 0.03, "jitter": 0.05, "loss": 0.2, "bandwidth": 300.0},  # reordered and lost packets
        {"loss": 0.3},  # no delay: packets arrive in the tick they are sent
        {"delay": 0.02, "jitter": 0.1, "frame_skip": 7},  # steps that are not a multiple of the sample period
        {"delay": 0.25, "action_mode": "via_point_impedance"},
    ],
    ids=lambda channel: ",".join(f"{k}={v}" for k, v in channel.items()),
)
def test_the_compiled_loop_is_the_python_loop_over_a_delayed_channel(channel: dict[str, Any]) -> None:
    env_id = "TeleCoop/ViaPointReach-v0"
    _assert_same(_rollout(env_id, "python", 40, **channel), _rollout(env_id, "compiled", 40, **channel))


@pytest.mark.slow
def test_a_delayed_drilling_run_is_the_python_loop() -> None:
    _assert_same(_rollout("TeleCoop/DrillWood-v0", "python", 30, delay=0.25), _rollout("TeleCoop/DrillWood-v0", "compiled", 30, delay=0.25))


def _pressing_hand(env: gym.Env, tool_seen: set[float] | None = None) -> Callable[[Any], np.ndarray]:
    """A hand on the master with the grasp pressed, moving the replica about and down,
    pressing and releasing the tool button every 70 ms; ``tool_seen`` collects the tool
    commands the replica's drill arm has had."""
    task, steps = unwrap(env, TeleCoopEnv), iter(range(10**9))

    def act(observation: Any) -> np.ndarray:
        k = next(steps)
        if tool_seen is not None:
            tool_seen.add(float(task.tool_command[0]))
        hand = [0.3 * np.sin(0.1 * k), 0.2 * np.cos(0.1 * k), -0.5 * min(1.0, k / 100), 0.1, 0.0, 0.0, 1.0, 1.0 if (k // 7) % 2 else -1.0]
        return np.concatenate([hand, np.zeros(7)]).astype(np.float32)

    return act


@pytest.mark.slow
@pytest.mark.parametrize(
    "channel",
    [
        {},
        {"delay": 0.25},  # the tool command reaches the replica 0.25 s after the button
        {"delay": 0.1, "passivity": "tdpa_er"},
        {"delay": 0.03, "jitter": 0.05, "loss": 0.2, "bandwidth": 300.0, "passivity": "tdpa"},
    ],
    ids=lambda channel: ",".join(f"{k}={v}" for k, v in channel.items()) or "ideal",
)
def test_the_simulated_master_runs_compiled_and_is_the_python_loop(channel: dict[str, Any]) -> None:
    """DrillWood in haptic mode: the master's coupling compiled every tick, the loop
    stopping where the master's tool command arrives."""
    env = unwrap(gym.make("TeleCoop/DrillWood-v0", action_mode="haptic"), TeleCoopEnv)
    assert env._compiled_ticks
    env.close()
    tool_seen: set[float] = set()
    kwargs: dict[str, Any] = {"action_mode": "haptic", "frame_skip": 10, **channel}
    python = _rollout("TeleCoop/DrillWood-v0", "python", 150, act=_pressing_hand, **kwargs)
    compiled = _rollout("TeleCoop/DrillWood-v0", "compiled", 150, act=lambda env: _pressing_hand(env, tool_seen), **kwargs)
    _assert_same(python, compiled)
    assert tool_seen == {-1.0, 1.0}  # the tool commands arrived at the replica inside compiled runs


def _switching_shared_operator(env: gym.Env) -> Callable[[Any], np.ndarray]:
    """The carrying operator's via-points with the left arm on the master (the hand moving
    it, tool toggling) for 1 s of every 2 s."""
    operator, steps = CarryOperator(env), iter(range(10**9))

    def act(observation: Any) -> np.ndarray:
        k = next(steps)
        hand = np.zeros(8)
        hand[0], hand[6], hand[7] = 0.3 * np.sin(0.2 * k), 1.0, 1.0 if (k // 7) % 2 else -1.0
        return np.concatenate([hand, operator.act(observation), [1.0 if (k // 10) % 2 else -1.0]]).astype(np.float32)

    return act


@pytest.mark.slow
def test_the_shared_mode_runs_compiled_and_is_the_python_loop() -> None:
    kwargs: dict[str, Any] = {"action_mode": "shared", "delay": 0.1, "jitter": 0.02, "act": _switching_shared_operator}
    _assert_same(_rollout("TeleCoop/BoxLoading-v0", "python", 60, **kwargs), _rollout("TeleCoop/BoxLoading-v0", "compiled", 60, **kwargs))


def test_a_person_at_a_device_keeps_the_python_loop() -> None:
    from telecoop_envs.teleop.haptic_coupling import HapticConfig

    class StillDevice:
        renders_force = False

        def read(self) -> MasterReading:
            return MasterReading(pose=np.zeros(6), velocity=np.zeros(6), grasp=False, tool=False)

        def send_feedback(self, wrench: np.ndarray) -> None:
            pass

    env = unwrap(gym.make("TeleCoop/DrillWood-v0", action_mode="haptic", haptic_config=HapticConfig(person=StillDevice())), TeleCoopEnv)
    assert not env._compiled_ticks  # the device is read in Python every tick
    env.close()


@pytest.mark.slow
def test_envs_of_different_tasks_alternating_and_in_threads_are_each_alone() -> None:
    ids = ("TeleCoop/ViaPointReach-v0", "TeleCoop/DrillWood-v0")
    alone = {env_id: _rollout(env_id, "compiled", 15)[0] for env_id in ids}
    envs = {env_id: gym.make(env_id) for env_id in ids}
    operators, observations = {}, {}
    seen: dict[str, list[np.ndarray]] = {env_id: [] for env_id in ids}
    for env_id, env in envs.items():
        observations[env_id], _ = env.reset(seed=5)
        operators[env_id] = scripted_operator(env_id, env)
        seen[env_id].append(observations[env_id])
    for _ in range(15):  # alternating, one step each
        for env_id, env in envs.items():
            observations[env_id], reward, *_ = env.step(operators[env_id].act(observations[env_id]))
            data = unwrap(env, TeleCoopEnv).data
            seen[env_id] += [observations[env_id], np.array([reward, data.time]), data.qpos.copy(), data.qvel.copy()]
    for env_id in ids:
        for x, y in zip(alone[env_id], seen[env_id], strict=True):
            np.testing.assert_array_equal(x, y)
    threaded: dict[str, list[np.ndarray]] = {}

    def run(env_id: str) -> None:
        threaded[env_id] = _rollout(env_id, "compiled", 15)[0]

    threads = [threading.Thread(target=run, args=(env_id,)) for env_id in ids]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for env_id in ids:
        for x, y in zip(alone[env_id], threaded[env_id], strict=True):
            np.testing.assert_array_equal(x, y)
    for env in envs.values():
        env.close()


def test_unknown_tick_loop_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown tick_loop 'c'"):
        gym.make("TeleCoop/ViaPointReach-v0", tick_loop="c")


def test_value_change_ticks_follow_the_newest_packet() -> None:
    arrival, sent = np.array([10, 11, 12, 15, 15]), np.array([3, 4, 2, 6, 7])
    values = np.array([1.0, 1.0, 0.0, 2.0, 3.0])
    # a late older packet (sent at 2) changes nothing; two arrivals in one tick apply once
    assert value_change_ticks(arrival, sent, values, 1, 0.0).tolist() == [10, 15]
    assert value_change_ticks(arrival, sent, values, 5, 1.0).tolist() == [15]


def _seen_by_reading(sends: list[int], travel: list[int | None], step_end: int, step_ticks: int, reads: int) -> set[int]:
    """The samples the operator gets, reading at every step end: the newest by send tick
    that has arrived (no later steps' packets)."""
    got = set()
    for k in range(reads):
        read = step_end + k * step_ticks
        arrived = [s for s, t in zip(sends, travel, strict=True) if t is not None and s + t <= read]
        if arrived:
            got.add(max(arrived))
    return got


def test_the_feedback_plan_marks_every_sample_the_operator_can_see() -> None:
    rng = np.random.default_rng(0)
    for _ in range(300):
        step_ticks = int(rng.integers(1, 40))
        step_end = 1000 + step_ticks
        period = int(rng.integers(1, 8))
        sends = list(range(1000, step_end, period))
        base, jitter, loss = int(rng.integers(0, 60)), int(rng.integers(0, 30)), rng.uniform(0.0, 0.5)
        travel = [None if rng.random() < loss else base + int(rng.integers(0, jitter + 1)) for _ in sends]
        travel_ticks = np.array([LOST if t is None else t for t in travel], dtype=np.int64)
        seen = feedback_samples_seen(np.array(sends, dtype=np.int64), travel_ticks, step_end, step_ticks)
        marked = {s for s, v in zip(sends, seen, strict=True) if v}
        got = _seen_by_reading(sends, travel, step_end, step_ticks, reads=200)
        assert got <= marked  # nothing the operator gets is skipped
        assert marked == got  # and, with no later packets, nothing is built in vain


def test_planned_sends_and_arrivals_are_what_sending_tick_by_tick_gives() -> None:
    config = ChannelConfig(delay=0.01, jitter=0.02, loss=0.25, bandwidth=333.0)
    planned, sent = DelayChannel(config, 1, 0.001), DelayChannel(config, 1, 0.001)
    for channel in (planned, sent):
        channel.reset(np.zeros(1), tick=0)
    for step in range(20):
        first = 37 * step
        planned.begin_step(37, np.random.default_rng(step))
        sent.begin_step(37, np.random.default_rng(step))
        ticks, travel = planned.planned_sends(first, first + 37).tolist(), planned.planned_arrivals(40)
        for tick in ticks:
            planned.send(tick, np.array([float(tick)]))
        actual = []
        for tick in range(first, first + 37):
            if sent.due(tick):
                before = (sent.sent, sent.lost)
                sent.send(tick, np.array([float(tick)]))
                actual.append(tick)
                assert (sent.lost > before[1]) == (travel[len(actual) - 1] == LOST)
        assert ticks == actual
        in_flight = [[(a, s, float(p[0])) for a, s, p in zip(*c.in_flight_before(10**6), strict=True)] for c in (planned, sent)]
        assert in_flight[0] == in_flight[1]
        for channel in (planned, sent):  # the receiver reads once a step, as the env does (the ring's contract)
            channel.receive(first + 36)
