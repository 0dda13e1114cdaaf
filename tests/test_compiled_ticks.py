"""The compiled tick loop gives the Python loop's rollouts bit for bit, and its plan of a
delayed channel's ticks misses nothing the replica or the operator would get."""

from __future__ import annotations

import threading
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from scripted_operators.registry import scripted_operator
from telecoop_envs import unwrap
from telecoop_envs.core.env import TeleCoopEnv
from telecoop_envs.teleop.channel import ChannelConfig, DelayChannel
from telecoop_envs.teleop.tick_events import command_apply_ticks, feedback_samples_seen


def _rollout(env_id: str, tick_loop: str, steps: int, seed: int = 5, **kwargs: Any) -> tuple[list[np.ndarray], list[Any]]:
    """The scripted operator's rollout: observations, rewards, the end states and infos."""
    env = gym.make(env_id, tick_loop=tick_loop, **kwargs)
    obs, _ = env.reset(seed=seed)
    operator = scripted_operator(env_id, env)
    arrays, infos = [obs], []
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(operator.act(obs))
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


def test_the_compiled_loop_is_the_python_loop_on_every_env(env_id: str) -> None:
    env = unwrap(gym.make(env_id), TeleCoopEnv)
    assert env._compiled_ticks  # the via-point mode over an ideal channel runs compiled
    env.close()
    _assert_same(_rollout(env_id, "python", 25), _rollout(env_id, "compiled", 25))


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


def test_a_delayed_drilling_run_is_the_python_loop_and_the_master_keeps_the_python_loop() -> None:
    _assert_same(_rollout("TeleCoop/DrillWood-v0", "python", 30, delay=0.25), _rollout("TeleCoop/DrillWood-v0", "compiled", 30, delay=0.25))
    haptic = unwrap(gym.make("TeleCoop/DrillWood-v0", action_mode="haptic"), TeleCoopEnv)
    assert not haptic._compiled_ticks  # the master works every tick
    haptic.close()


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


def test_command_apply_ticks_follow_the_newest_packet() -> None:
    payload = {step: np.array([float(step)]) for step in range(5)}
    packets = [(10, 3, payload[1]), (11, 4, payload[1]), (12, 2, payload[0]), (15, 6, payload[2]), (15, 7, payload[3])]
    # a late older packet (sent at 2) changes nothing; two arrivals in one tick apply once
    assert command_apply_ticks(packets, held_since=1, applied_step=0.0) == [10, 15]
    assert command_apply_ticks(packets, held_since=5, applied_step=1.0) == [15]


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
        seen = feedback_samples_seen(sends, travel, step_end, step_ticks)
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
        ticks, travel = planned.planned_sends(first, first + 37), planned.planned_arrivals(40)
        for tick in ticks:
            planned.send(tick, np.array([float(tick)]))
        actual = []
        for tick in range(first, first + 37):
            if sent.due(tick):
                before = (sent.sent, sent.lost)
                sent.send(tick, np.array([float(tick)]))
                actual.append(tick)
                assert (sent.lost > before[1]) == (travel[len(actual) - 1] is None)
        assert ticks == actual
        in_flight = [[(a, s, float(p[0])) for a, s, p in c.in_flight_before(10**6)] for c in (planned, sent)]
        assert in_flight[0] == in_flight[1]
        for channel in (planned, sent):  # the receiver reads once a step, as the env does (the ring's contract)
            channel.receive(first + 36)
