"""What a learned operator sees and does (field selection, residual actions), the
evaluation's results, and the shipped policies (the residual and shipped-policy tests
need the train extra)."""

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
from learned_operators.config import default_hyperparams
from learned_operators.evaluate import evaluate, main, run_episode
from learned_operators.policy_input import PolicyInput, selected_indices
from learned_operators.policy_operator import MODELS_FOLDER, shipped_policies
from learned_operators.train import train
from scripted_operators import CarryOperator, PlacingCarryOperator, ViaPointReachOperator
from telecoop_envs import TeleCoopEnv, unwrap

needs_sb3 = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None, reason="the train extra is not installed")
ENV = "TeleCoop/ViaPointReach-v0"


def test_field_patterns_select_the_observation_and_bad_ones_are_refused() -> None:
    env = gym.make(ENV)
    layout = unwrap(env, TeleCoopEnv).observation_layout
    kept = selected_indices(layout, ["*/setpoint_*"])
    dropped = {i for name in ("left/setpoint_pos", "left/setpoint_rot", "right/setpoint_pos", "right/setpoint_rot")
               for i in range(layout.slices[name].start, layout.slices[name].stop)}  # fmt: skip
    assert set(kept) == set(range(layout.size)) - dropped
    with pytest.raises(ValueError, match="matches no field"):
        selected_indices(layout, ["*/setpiont_*"])
    with pytest.raises(ValueError, match="every observation field"):
        selected_indices(layout, ["*"])
    with pytest.raises(ValueError, match="residual_scale"):
        PolicyInput(env, ENV, residual_scale=-0.1)
    env.close()


def _assert_zero_residual_acts_as(env_id: str, policy_input_kwargs: dict[str, Any], operator_type: type, seed: int, steps: int) -> None:
    """A zero correction through ``PolicyInput`` gives, step by step, the actions of
    ``operator_type`` driving a twin env from the same seed."""
    env, twin = gym.make(env_id), gym.make(env_id)
    policy_input, operator = PolicyInput(env, env_id, **policy_input_kwargs), operator_type(twin)
    obs, _ = env.reset(seed=seed)
    twin_obs, _ = twin.reset(seed=seed)
    policy_input.reset()
    for _ in range(steps):
        policy_input.observe(obs)
        action = policy_input.action(np.zeros(env.action_space.shape or (), dtype=np.float32))
        np.testing.assert_array_equal(action, operator.act(twin_obs))
        obs, *_ = env.step(action)
        twin_obs, *_ = twin.step(action)
    env.close()
    twin.close()


def test_a_zero_residual_is_the_scripted_operator() -> None:
    _assert_zero_residual_acts_as(ENV, {"residual_scale": 0.3}, ViaPointReachOperator, seed=4, steps=30)


def test_a_zero_residual_on_a_named_operator_is_that_operator_and_a_bad_name_is_refused() -> None:
    """``residual_operator`` picks the scripted operator the residual corrects (here the
    carrying operator that closes its return on the object, not the env's own)."""
    env_id = "TeleCoop/HumanHeldDrill-v0"
    placing: dict[str, Any] = {"residual_scale": 0.04, "residual_operator": "placing_carry"}
    _assert_zero_residual_acts_as(env_id, placing, PlacingCarryOperator, seed=2, steps=20)
    env = gym.make(env_id)
    assert type(PolicyInput(env, env_id, **placing).scripted) is PlacingCarryOperator
    assert type(PolicyInput(env, env_id, residual_scale=0.04).scripted) is CarryOperator
    with pytest.raises(ValueError, match="unknown scripted operator"):
        PolicyInput(env, env_id, residual_scale=0.04, residual_operator="placing")
    hyperparams = default_hyperparams(env_id, "ppo")
    with pytest.raises(ValueError, match="unknown residual_operator"):
        TrainConfig(env_id, "ppo", {}, hyperparams | {"residual_scale": 0.04, "residual_operator": "placing"})
    with pytest.raises(ValueError, match="needs residual_scale > 0"):
        TrainConfig(env_id, "ppo", {}, hyperparams | {"residual_operator": "placing_carry"})
    env.close()


def test_a_held_decision_is_one_wrapper_step_of_several_env_steps_and_the_operator_holds_it_too() -> None:
    """``decision_interval``: one step of the training wrapper is 3 env steps with the
    policy's correction held, the rewards summed; the operator that acts every env step
    asks its policy on the first of each 3 and gives the same env actions."""
    from learned_operators.policy_input import PolicyInputWrapper

    class Recorder(gym.Wrapper):
        actions: list[np.ndarray] = []

        def step(self, action: np.ndarray) -> Any:
            self.actions.append(np.array(action))
            return self.env.step(action)

    spec: dict[str, Any] = {"residual_scale": 0.1, "decision_interval": 3}
    wrapped = PolicyInputWrapper(Recorder(gym.make(ENV)), ENV, **spec)
    assert np.all(wrapped.policy_input.action_space.high == pytest.approx(10.0))  # the correction reaches every env action
    plain = gym.make(ENV)
    wrapped.reset(seed=2)
    plain.reset(seed=2)
    decisions = [np.full(14, 0.5 * k - 1.0, dtype=np.float32) for k in range(4)]
    rewards = [float(wrapped.step(decision)[1]) for decision in decisions]
    assert len(Recorder.actions) == 12

    class Decider:  # a policy whose k-th decision is decisions[k]
        action_space = wrapped.action_space
        calls = 0

        def predict(self, observation: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
            Decider.calls += 1
            return decisions[Decider.calls - 1], None

    operator = PolicyOperator(Decider(), PolicyInput(plain, ENV, **spec))
    operator.reset()
    obs, _ = plain.reset(seed=2)
    per_step = []
    for recorded in Recorder.actions:
        action = operator.act(obs)
        np.testing.assert_array_equal(action, recorded)
        obs, reward, *_ = plain.step(action)
        per_step.append(float(reward))
    assert Decider.calls == 4
    np.testing.assert_allclose(rewards, np.reshape(per_step, (4, 3)).sum(axis=1))
    wrapped.close()
    plain.close()


@pytest.mark.slow
def test_the_evaluation_reports_every_cell_with_its_spread() -> None:
    summary = evaluate(ENV, ["scripted", "random"], controllers=["fic"], delays=[0.0, 0.25], episodes=1)
    assert set(summary) == {f"{o}/fic/{d}" for o in ("scripted", "random") for d in ("0", "0.25")}
    for cell in summary.values():
        assert {"operator", "controller", "delay_s", "episodes", "return", "success_rate", "length", "diverged", "metrics"} <= set(cell)
        assert set(cell["return"]) == {"mean", "std", "n"} and cell["diverged"] == 0
        assert np.isfinite(cell["metrics"]["target_error_mm"]["mean"])
    # the scripted operator reaches the targets, random actions do not
    assert summary["scripted/fic/0"]["return"]["mean"] > summary["random/fic/0"]["return"]["mean"] + 10.0
    assert summary["scripted/fic/0"]["metrics"]["target_error_mm"]["mean"] < summary["random/fic/0"]["metrics"]["target_error_mm"]["mean"]


@pytest.mark.slow
def test_the_evaluation_pairs_every_operator_with_the_scripted_one_seed_by_seed() -> None:
    summary = evaluate(ENV, ["random", "scripted"], controllers=["fic"], delays=[0.0], episodes=2)
    scripted, random = summary["scripted/fic/0"], summary["random/fic/0"]
    assert list(random["returns_by_seed"]) == ["3000", "3001"] and "return_minus_scripted" not in scripted  # the report seeds
    differences = [random["returns_by_seed"][s] - scripted["returns_by_seed"][s] for s in ("3000", "3001")]
    paired = random["return_minus_scripted"]
    assert paired["n"] == 2 and paired["mean"] == pytest.approx(np.mean(differences)) and paired["mean"] < -10.0
    assert paired["standard_error"] == pytest.approx(np.std(differences, ddof=1) / np.sqrt(2))


@pytest.mark.slow
def test_the_unseen_seed_set_reports_on_seeds_apart_from_the_report_ones(tmp_path: pathlib.Path) -> None:
    summary = evaluate(ENV, ["scripted"], controllers=["fic"], delays=[0.0], episodes=2, seed_set="unseen")
    assert list(summary["scripted/fic/0"]["returns_by_seed"]) == ["4000", "4001"]
    with pytest.raises(ValueError, match="unknown seed set"):
        evaluate(ENV, ["scripted"], controllers=["fic"], delays=[0.0], episodes=1, seed_set="mine")
    one_episode = f"--env {ENV} --operators scripted --controllers fic --delays 0 --episodes 1 --out {tmp_path}".split()
    main([*one_episode, "--seed-set", "unseen"])
    record = json.loads((tmp_path / "evaluation_viapointreach_unseen.json").read_text())
    assert record["seeds"]["report"] == "4000-4000" and record["seeds"]["set"] == "unseen"
    assert "--seed-set unseen" in record["command"]
    main([*one_episode, "--name", "mine"])
    assert "--name mine" in json.loads((tmp_path / "mine.json").read_text())["command"]  # the command rewrites the same file


def test_an_unknown_operator_or_a_policy_of_another_env_is_refused() -> None:
    with pytest.raises(FileNotFoundError, match="neither a training run"):
        run_episode(ENV, {}, "no-such-policy", "fic", 0.0, 1000)
    with pytest.raises(ValueError, match="unknown env id"):
        evaluate("TeleCoop/Nope-v0", ["scripted"], controllers=["fic"], delays=[0.0], episodes=1)


@pytest.mark.slow
@pytest.mark.training
@needs_sb3
def test_a_residual_run_reloads_with_its_env_and_needs_it(tmp_path: pathlib.Path) -> None:
    hyperparams = default_hyperparams(ENV, "ppo") | {"n_envs": 1, "n_timesteps": 128, "n_steps": 64, "batch_size": 64, "n_epochs": 1}
    hyperparams |= {"residual_scale": 0.2, "exclude_observations": ["*/setpoint_*"]}
    run = train(TrainConfig(ENV, "ppo", {}, hyperparams, eval_freq=64, eval_episodes=1), tmp_path, progress=False)
    with pytest.raises(ValueError, match="load it with its env"):
        PolicyOperator.load(run)
    env = gym.make(ENV)
    operator = PolicyOperator.load(run, env)
    obs, _ = env.reset(seed=0)
    operator.reset()
    action = operator.act(obs)
    assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0)
    env.close()


@pytest.mark.slow
@needs_sb3
@pytest.mark.parametrize("name", shipped_policies())
def test_every_shipped_policy_loads_and_runs_an_episode(name: str) -> None:
    """On its env in its action mode (the training's env kwargs, an episode of at most
    6 s: a haptic episode at 100 Hz steps is 60 s long)."""
    config = TrainConfig.load(MODELS_FOLDER / name / "config.json")
    kwargs = {k: v for k, v in config.env_kwargs.items() if k not in ("controller", "delay", "max_episode_steps")}
    steps = 600 if kwargs.get("action_mode") == "haptic" else None
    result = run_episode(config.env_id, {**kwargs, "max_episode_steps": steps}, name, "fic", 0.0, 1000)
    assert not result.diverged and result.length > 0 and np.isfinite(result.episode_return)


@pytest.mark.training
@needs_sb3
def test_a_haptic_policy_feels_the_fed_back_wrench_and_moves_the_master(tmp_path: pathlib.Path) -> None:
    """A policy trained in haptic mode acts at the operator's seat of the paper: a residual
    on the scripted human's hand action at 100 Hz (the master's arm's set-point moves only
    through the channel), seeing the wrench fed back to the master."""
    env_id = "TeleCoop/DrillWood-v0"
    env_kwargs: dict[str, Any] = {"controller": "fic", "action_mode": "haptic", "frame_skip": 10, "delay": 0.1, "max_episode_steps": 40}
    hyperparams = default_hyperparams(env_id, "ppo") | {
        "n_envs": 1, "n_timesteps": 64, "n_steps": 32, "batch_size": 32, "residual_scale": 0.005,
        "exclude_observations": ["*/setpoint_*"],
    }  # fmt: skip
    run = train(TrainConfig(env_id, "ppo", env_kwargs, hyperparams, seed=0, eval_freq=10**9, eval_episodes=1), tmp_path, progress=False)
    env = gym.make(env_id, **env_kwargs)
    task = unwrap(env, TeleCoopEnv)
    operator = PolicyOperator.load(run, env)
    layout, policy_input = task.observation_layout, operator.policy_input
    assert policy_input is not None
    feedback = layout.slices["master/feedback_wrench"]
    assert set(range(feedback.start, feedback.stop)) <= set(policy_input.indices.tolist())
    haptic = task.link.haptic
    assert haptic is not None
    observation, _ = env.reset(seed=0)
    held = haptic.held_position.copy()
    for _ in range(5):  # the grasp pressed, the hand moving; the master's state 0.1 s on its way
        action = operator.act(observation)
        observation, *_ = env.step(action)
        np.testing.assert_allclose(haptic.hand_target, np.clip(action[:6], -1.0, 1.0) * haptic.hand_reach)
        np.testing.assert_array_equal(haptic.held_position, held)
    env.close()
