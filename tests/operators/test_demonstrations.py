"""Demonstrations: recorded as the policy would decide, cloned into PPO before RL, and
bad demonstration configs refused by name."""

from __future__ import annotations

import importlib.util
import json
import pathlib
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from learned_operators import PolicyOperator, TrainConfig
from learned_operators.config import DemonstrationConfig
from learned_operators.demonstrations import Demonstrations, record
from learned_operators.policy_input import PolicyInput
from scripted_operators import AnticipatingReachOperator

needs_sb3 = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None, reason="the train extra is not installed")
ENV = "TeleCoop/ViaPointReach-v0"
RESIDUAL: dict[str, Any] = {"exclude": ("*/setpoint_*",), "residual_scale": 0.04, "decision_interval": 5}


def test_a_demonstrated_action_is_the_correction_that_gives_it() -> None:
    env = gym.make(ENV)
    seen_by = PolicyInput(env, ENV, **RESIDUAL)
    observation, _ = env.reset(seed=3)
    seen_by.reset()
    seen_by.observe(observation)
    wanted = AnticipatingReachOperator(env, lead_time=10.0).act(observation)  # heads for the box centres now
    correction = seen_by.policy_action_for(wanted)
    assert np.abs(correction).max() > 1.0  # more than one std of the exploration noise: a real correction
    np.testing.assert_allclose(seen_by.action(correction), wanted, atol=1e-6)
    env.close()


@pytest.mark.slow
def test_the_recording_holds_each_decision_and_sums_its_rewards() -> None:
    """A plain via-point demonstrator on a residual run is no correction at all; the
    anticipating one is one only in the last seconds before a switch. Each episode of
    200 steps is 40 decisions of 5 steps, and each decision's rewards add up to the
    episode's return."""
    kwargs = [{"controller": "fic"}]
    plain = record(ENV, kwargs, RESIDUAL, DemonstrationConfig("via_point_reach", episodes=1))
    assert plain.observations.shape[0] == plain.actions.shape[0] == 40
    assert np.all(plain.actions == 0.0)
    anticipating = record(ENV, kwargs, RESIDUAL, DemonstrationConfig("anticipating_reach", {"lead_time": 0.6}, episodes=1))
    corrected = np.abs(anticipating.actions).max(axis=1) > 0.0
    assert 0 < corrected.sum() < 40
    assert anticipating.rewards.sum() == pytest.approx(anticipating.returns[0])
    assert anticipating.returns[0] > plain.returns[0]  # anticipating pays on this seed


@pytest.mark.slow
def test_the_recording_is_seeded_and_its_noise_reaches_the_env_not_the_labels() -> None:
    """DART: the executed decisions are noisy (from a generator seeded by the episode),
    the recorded ones are the demonstrator's, and the same config records the same."""
    kwargs = [{"controller": "fic"}]
    clean = record(ENV, kwargs, RESIDUAL, DemonstrationConfig("via_point_reach", episodes=1, noise=0.0))
    noisy = record(ENV, kwargs, RESIDUAL, DemonstrationConfig("via_point_reach", episodes=1, noise=1.0))
    again = record(ENV, kwargs, RESIDUAL, DemonstrationConfig("via_point_reach", episodes=1, noise=1.0))
    assert np.all(noisy.actions == 0.0) and not np.allclose(noisy.rewards, clean.rewards)
    np.testing.assert_array_equal(noisy.observations, again.observations)
    np.testing.assert_array_equal(noisy.rewards, again.rewards)


def test_discounted_returns_stop_at_each_episode_end() -> None:
    demonstrations = Demonstrations(np.zeros((4, 1)), np.zeros((4, 1)), np.ones(4), np.array([0, 0, 1, 1]), np.array([2.0, 2.0]))
    np.testing.assert_allclose(demonstrations.discounted_returns(np.ones(4), 0.5), [1.5, 1.0, 1.5, 1.0])


def test_bad_demonstration_configs_raise_naming_what_is_wrong() -> None:
    with pytest.raises(ValueError, match="unknown demonstrator 'oracle'"):
        DemonstrationConfig("oracle")
    with pytest.raises(ValueError, match="unknown demonstrations key"):
        TrainConfig(ENV, "ppo", hyperparams={"demonstrations": {"operator": "anticipating_reach", "episode": 3}})
    with pytest.raises(ValueError, match="PPO only"):
        TrainConfig(ENV, "sac", hyperparams={"demonstrations": {"operator": "anticipating_reach"}})
    with pytest.raises(ValueError, match="episodes must be an integer >= 1"):
        DemonstrationConfig("anticipating_reach", episodes=0)
    with pytest.raises(ValueError, match="noise must be >= 0"):
        DemonstrationConfig("anticipating_reach", noise=float("nan"))
    with pytest.raises(ValueError, match="lead_tim"):
        record(ENV, [{}], RESIDUAL, DemonstrationConfig("anticipating_reach", {"lead_tim": 1.0}, episodes=1))


@pytest.mark.slow
@pytest.mark.training
@needs_sb3
def test_a_run_with_demonstrations_starts_rl_from_their_clone(tmp_path: pathlib.Path) -> None:
    """The clone fits the demonstrated corrections, the first evaluation (before any RL
    step) scores the clone, and the saved policy reloads with its config."""
    from learned_operators.train import train

    hyperparams = {
        "n_envs": 1, "n_timesteps": 64, "n_steps": 64, "batch_size": 64, "n_epochs": 1, "learning_rate": 1e-4,
        "residual_scale": 0.04, "exclude_observations": ["*/setpoint_*"], "decision_interval": 5,
        "demonstrations": {
            "operator": "anticipating_reach", "operator_kwargs": {"lead_time": 0.6}, "episodes": 4, "epochs": 400, "batch_size": 32,
            "learning_rate": 3e-3, "holdout": 0.25,
        },
    }  # fmt: skip
    config = TrainConfig(ENV, "ppo", {"controller": "fic"}, hyperparams, eval_freq=1000, eval_episodes=1)
    run = train(config, tmp_path, progress=False)
    fit = json.loads((run / "pretraining.json").read_text())
    assert fit["decisions"] == 4 * 40 and fit["actions_explained_fit"] > 0.8
    assert fit["actions_explained_held_out"] is not None
    evaluations = json.loads((run / "evaluations.json").read_text())
    assert evaluations[0]["timesteps"] == 0
    env = gym.make(ENV)
    assert PolicyOperator.load(run, env).config == config
    env.close()


def test_a_scripted_operator_is_found_by_name_in_configs_and_evaluations() -> None:
    from learned_operators.operators import make_operator
    from scripted_operators.registry import named_operator

    env = gym.make(ENV)
    assert isinstance(make_operator("anticipating_reach", ENV, env, seed=0), AnticipatingReachOperator)
    operator = named_operator("anticipating_reach", env, lead_time=1.5)
    assert isinstance(operator, AnticipatingReachOperator) and operator.lead_time == 1.5
    with pytest.raises(ValueError, match="unknown scripted operator 'nope'"):
        named_operator("nope", env)
    env.close()
