"""The anticipating and pointing reach operators and the learning probes' measurements."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from benchmarks.reach_learning_probes import HOLD_START, cost_exponent, held_offset_trace
from scripted_operators import AnticipatingReachOperator, PointingReachOperator, ViaPointReachOperator
from telecoop_envs import ViaPointReachEnv, unwrap

ENV = "TeleCoop/ViaPointReach-v0"


def test_the_anticipating_operator_heads_for_the_box_centre_only_before_a_switch() -> None:
    env, twin = gym.make(ENV, target_period=1.0), gym.make(ENV, target_period=1.0)
    anticipating, plain = AnticipatingReachOperator(env, lead_time=0.3, blend=1.0), ViaPointReachOperator(twin)
    u = unwrap(env, ViaPointReachEnv)
    obs, _ = env.reset(seed=1)
    twin.reset(seed=1)
    centres = np.asarray(u.operator_facts().target_box_centres)
    for _ in range(10):
        position, _ = anticipating.goal(obs)
        early = u.observation_layout.get(obs, "time_to_switch")[0] >= 0.3
        np.testing.assert_allclose(position, plain.goal(obs)[0] if early else centres)
        obs, *_ = env.step(anticipating.act(obs))
    np.testing.assert_array_equal(AnticipatingReachOperator(env, blend=0.0).act(obs), plain.act(obs))
    for kwargs in ({"lead_time": -1.0}, {"blend": 1.5}, {"blend": float("nan")}):
        with pytest.raises(ValueError):
            AnticipatingReachOperator(env, **kwargs)
    env.close()
    twin.close()


def test_the_pointing_operator_asks_for_the_point_past_each_target_on_the_line_from_the_tcp() -> None:
    env = gym.make("TeleCoop/ViaPointReach-v1")
    pointing, plain = PointingReachOperator(env, past=0.2), ViaPointReachOperator(env)
    u = unwrap(env, ViaPointReachEnv)
    obs, _ = env.reset(seed=2)
    for _ in range(5):
        position, rotation = pointing.goal(obs)
        target, target_rotation = plain.goal(obs)
        tcp = np.stack([u.observation_layout.get(obs, f"{a.name}/tcp_pos") for a in u.arms])
        beyond = position - target
        np.testing.assert_allclose(np.linalg.norm(beyond, axis=1), 0.2)  # 0.2 m past the target
        toward = (target - tcp) / np.linalg.norm(target - tcp, axis=1, keepdims=True)
        np.testing.assert_allclose(beyond / 0.2, toward, atol=1e-12)  # on the line from the TCP through it
        np.testing.assert_array_equal(rotation, target_rotation)
        obs, *_ = env.step(pointing.act(obs))
    np.testing.assert_array_equal(PointingReachOperator(env, past=0.0).act(obs), plain.act(obs))
    for past in (-0.1, float("inf")):
        with pytest.raises(ValueError, match="past"):
            PointingReachOperator(env, past=past)


def test_a_held_via_point_offset_moves_the_arm_more_the_longer_it_is_held() -> None:
    """The via-point path is jerk-limited: one step of an offset moves the TCP a fraction of
    what holding it does (the probe's premise), and nothing moves before it starts."""
    base, one, ten = (np.asarray(held_offset_trace(k)) for k in (0, 1, 10))
    np.testing.assert_array_equal(one[:HOLD_START], base[:HOLD_START])
    one_step, held = np.abs(one - base).max(), np.abs(ten - base).max()
    assert 0.0 < one_step < 0.3 * held


def test_the_cost_exponent_is_the_log_log_slope() -> None:
    eps = (0.01, 0.02, 0.04)
    assert cost_exponent(eps, [3.0 * e for e in eps]) == pytest.approx(1.0)
    assert cost_exponent(eps, [3.0 * e**2 for e in eps]) == pytest.approx(2.0)
