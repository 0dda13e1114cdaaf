"""Training a learned operator: the run trains (its weights move), saves its normalisation
and config, reloads to act exactly as it did, and bad configs are refused by name (needs
the train extra)."""

from __future__ import annotations

import importlib.util
import json
import pathlib

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # registers the environments; its ENVIRONMENTS lists them
from learned_operators import PolicyOperator, TrainConfig
from learned_operators.algorithm import algorithm_class
from learned_operators.config import default_hyperparams
from learned_operators.train import train
from learned_operators.training_envs import training_env
from telecoop_envs import ViaPointReachEnv, unwrap

needs_sb3 = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None, reason="the train extra is not installed")
ENV = "TeleCoop/ViaPointReach-v0"


def _tiny(algo: str) -> TrainConfig:
    """A few hundred steps of the plain pipeline: the policy sees the whole observation and acts alone."""
    hyperparams = {k: v for k, v in default_hyperparams(ENV, algo).items() if k not in ("exclude_observations", "residual_scale")}
    if algo == "ppo":
        hyperparams.update(n_envs=2, n_timesteps=256, n_steps=64, batch_size=64, n_epochs=2)
    else:
        hyperparams.update(n_envs=1, n_timesteps=150, learning_starts=50, batch_size=32)
    return TrainConfig(ENV, algo, {"controller": "fic"}, hyperparams, seed=0, eval_freq=100, eval_episodes=1)


@pytest.mark.slow
@pytest.mark.training
@needs_sb3
@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_a_tiny_run_trains_saves_and_reloads_identically(algo: str, tmp_path: pathlib.Path) -> None:
    config = _tiny(algo)
    cls = algorithm_class(algo)
    untrained = cls("MlpPolicy", gym.make(ENV), seed=0, device="cpu", **config.algorithm_kwargs)
    before = [p.detach().clone() for p in untrained.policy.parameters()]
    run = train(config, tmp_path, progress=False)
    saved = {p.name for p in run.iterdir()}
    assert {"config.json", "final_model.zip", "vecnormalize.pkl", "best_model.zip", "best_vecnormalize.pkl", "evaluations.json"} <= saved
    assert (run / "tb").is_dir() or importlib.util.find_spec("tensorboard") is None  # TensorBoard logs (the train extra has it)
    evaluations = json.loads((run / "evaluations.json").read_text())
    assert [e["timesteps"] for e in evaluations] == sorted(e["timesteps"] for e in evaluations) and len(evaluations) >= 1
    assert TrainConfig.load(run / "config.json") == config
    env = gym.make(ENV)
    operator = PolicyOperator.load(run, env)
    final = cls.load(str(run / "final_model.zip"), device="cpu")
    moved = any(not np.allclose(a.numpy(), b.detach().numpy()) for a, b in zip(before, final.policy.parameters(), strict=True))
    assert moved, "training left every weight where the seed put it"
    obs, _ = env.reset(seed=0)
    again = PolicyOperator.load(run, env)
    a, b = operator.act(obs), again.act(obs)
    assert a.shape == env.action_space.shape and np.array_equal(a, b)
    assert not np.array_equal(operator.normalizer.normalize_obs(obs), obs)  # the saved normalisation is applied
    env.close()


@pytest.mark.slow
@pytest.mark.training
@needs_sb3
def test_a_policy_refuses_an_env_with_another_observation_space(tmp_path: pathlib.Path) -> None:
    run = train(_tiny("ppo"), tmp_path, progress=False)
    env = gym.make("TeleCoop/DrillWood-v0")
    with pytest.raises(ValueError, match="observation_space"):
        PolicyOperator.load(run, env)
    env.close()


def test_bad_configs_raise_naming_what_is_wrong(tmp_path: pathlib.Path) -> None:
    with pytest.raises(ValueError, match="unknown algorithm 'dqn'"):
        algorithm_class("dqn")
    with pytest.raises(ValueError, match="unknown env id"):
        TrainConfig("TeleCoop/Nope-v0", "sac")
    with pytest.raises(ValueError, match="unknown algorithm"):
        TrainConfig(ENV, "a2c")
    path = tmp_path / "config.json"
    path.write_text(json.dumps({"env_id": ENV, "algo": "sac", "learning_rat": 1e-3}))
    with pytest.raises(ValueError, match="learning_rat"):
        TrainConfig.load(path)


@pytest.mark.slow
@pytest.mark.training
@needs_sb3
def test_each_training_env_runs_its_variant_of_the_env(tmp_path: pathlib.Path) -> None:
    base = _tiny("ppo")
    config = TrainConfig(ENV, "ppo", base.env_kwargs, base.hyperparams, eval_freq=100, eval_episodes=1,
                         env_kwargs_per_env=[{"delay": 0.0}, {"delay": 1.0}])  # fmt: skip
    delays = []
    for rank in range(4):
        env = training_env(config, rank)
        delays.append(unwrap(env, ViaPointReachEnv).link.channel.delay)
        assert unwrap(env, ViaPointReachEnv).controller_name == "fic"  # the shared kwargs stay
        env.close()
    assert delays == [0.0, 1.0, 0.0, 1.0]
    run = train(config, tmp_path, progress=False)
    assert TrainConfig.load(run / "config.json") == config
    for evaluation in json.loads((run / "evaluations.json").read_text()):  # the best checkpoint is the best over both
        assert [v["env_kwargs"]["delay"] for v in evaluation["variants"]] == [0.0, 1.0]
        assert evaluation["mean_return"] == pytest.approx(np.mean([v["mean_return"] for v in evaluation["variants"]]))
    with pytest.raises(ValueError, match="multiple of the 3 env_kwargs_per_env"):
        TrainConfig(ENV, "ppo", {}, {"n_envs": 2}, env_kwargs_per_env=[{"delay": 0.0}, {"delay": 0.25}, {"delay": 1.0}])
    with pytest.raises(ValueError, match="list of env kwargs dicts"):
        TrainConfig(ENV, "ppo", {}, {"n_envs": 2}, env_kwargs_per_env=[0.5])  # type: ignore[list-item]


@pytest.mark.training
@needs_sb3
def test_an_unknown_hyperparameter_raises(tmp_path: pathlib.Path) -> None:
    config = TrainConfig(ENV, "ppo", {}, {**_tiny("ppo").hyperparams, "n_stepz": 64}, eval_freq=100, eval_episodes=1)
    with pytest.raises(ValueError, match="n_stepz"):
        train(config, tmp_path, progress=False)


@pytest.mark.slow
@pytest.mark.training
@needs_sb3
def test_annealed_exploration_ends_at_its_final_log_std(tmp_path: pathlib.Path) -> None:
    """``log_std_final``: PPO's log std is not learned but set from the schedule at each
    rollout (256 steps in rollouts of 128: the last one starts half way, at -3.5)."""
    tiny = _tiny("ppo")
    hyperparams = {**tiny.hyperparams, "policy_kwargs": {"log_std_init": -2.0}, "log_std_final": -5.0}
    config = TrainConfig(ENV, "ppo", tiny.env_kwargs, hyperparams, seed=0, eval_freq=1000, eval_episodes=1)
    assert config.log_std_schedule == (-2.0, -5.0)
    run = train(config, tmp_path, progress=False)
    final = algorithm_class("ppo").load(str(run / "final_model.zip"), device="cpu")
    np.testing.assert_allclose(final.policy.log_std.detach().numpy(), -3.5)


def test_annealing_is_refused_where_it_means_nothing() -> None:
    for algo, extra in (("sac", {}), ("ppo", {"use_sde": True})):
        with pytest.raises(ValueError, match="log_std_final"):
            TrainConfig(ENV, algo, {}, {"log_std_final": -4.0, **extra})
    with pytest.raises(ValueError, match="finite"):
        TrainConfig(ENV, "ppo", {}, {"log_std_final": float("nan")})


@pytest.mark.slow
@pytest.mark.training
@needs_sb3
def test_a_privileged_critic_sees_the_next_targets_and_the_actor_never_does(tmp_path: pathlib.Path) -> None:
    """``privileged_critic``: the policy's observation ends with the env's privileged
    entries; after training, changing them changes the critic's value and leaves the
    actor's action exactly as it was; the loaded operator acts on zeros there."""
    import torch

    tiny = _tiny("ppo")
    hyperparams = {**tiny.hyperparams, "privileged_critic": True}
    run = train(TrainConfig(ENV, "ppo", tiny.env_kwargs, hyperparams, seed=0, eval_freq=1000, eval_episodes=1), tmp_path, progress=False)
    env = gym.make(ENV)
    operator = PolicyOperator.load(run, env)
    policy, policy_input = operator.model.policy, operator.policy_input
    assert policy_input is not None
    obs, _ = env.reset(seed=0)
    plain = policy_input.observe(obs)
    assert plain.shape == (policy.actor_observation_dim + 20,) and not plain[policy.actor_observation_dim :].any()
    privileged = policy_input.observe(obs, unwrap(env, ViaPointReachEnv).privileged_observation())
    tensors = [torch.as_tensor(operator.normalizer.normalize_obs(x)[None], dtype=torch.float32) for x in (plain, privileged)]
    with torch.no_grad():
        means = [policy.get_distribution(t).distribution.mean for t in tensors]
        values = [policy.predict_values(t) for t in tensors]
    assert torch.equal(means[0], means[1])
    assert not torch.equal(values[0], values[1])
    env.close()


def test_a_privileged_critic_is_refused_where_it_means_nothing() -> None:
    with pytest.raises(ValueError, match="PPO only"):
        TrainConfig(ENV, "sac", {}, {"privileged_critic": True})
    with pytest.raises(ValueError, match="true or false"):
        TrainConfig(ENV, "ppo", {}, {"privileged_critic": "yes"})
    from learned_operators.policy_input import PolicyInput

    env = gym.make("TeleCoop/DrillWood-v0")
    with pytest.raises(ValueError, match="no privileged observation"):
        PolicyInput(env, "TeleCoop/DrillWood-v0", privileged=True)
    env.close()


def test_every_documented_experiment_config_loads() -> None:
    """The runs docs/learned_operators.md reports rerun from their configs (``--config``)."""
    folder = pathlib.Path(__file__).parents[2] / "learned_operators" / "experiments"
    configs = sorted(folder.glob("*.json"))
    assert configs
    listed = (folder / "README.md").read_text()
    for path in configs:
        config = TrainConfig.load(path)
        assert config.env_id in telecoop_envs.ENVIRONMENTS and f"`{path.name}`" in listed, path.name


def _her(timesteps: int = 300) -> TrainConfig:
    """SAC with hindsight experience replay on ViaPointReach's goal, a few hundred steps."""
    hyperparams = {**default_hyperparams("rl-card", "sac"), "n_timesteps": timesteps, "learning_starts": 250, "batch_size": 32,
                   "goal_reward": "sparse", "replay_buffer_class": "HerReplayBuffer",
                   "replay_buffer_kwargs": {"n_sampled_goal": 4, "goal_selection_strategy": "future"}}  # fmt: skip
    return TrainConfig("TeleCoop/ViaPointReach-v1", "sac", {"controller": "fic"}, hyperparams, seed=0, eval_freq=300, eval_episodes=1)


@pytest.mark.slow
@pytest.mark.training
@needs_sb3
def test_a_goal_conditioned_run_trains_on_relabelled_goals_and_acts_on_the_plain_env(tmp_path: pathlib.Path) -> None:
    config = _her()
    env = training_env(config, 0)
    assert isinstance(env.observation_space, gym.spaces.Dict) and env.observation_space["desired_goal"].shape == (12,)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    assert reward == -1.0 and info["task_reward"] < 0.0  # the goal reward, the task's kept in info
    run = train(config, tmp_path, progress=False)
    model = algorithm_class("sac").load(str(run / "final_model.zip"), env=training_env(config, 0), device="cpu")
    assert type(model.replay_buffer).__name__ == "HerReplayBuffer"
    plain = gym.make("TeleCoop/ViaPointReach-v1")
    operator, again = PolicyOperator.load(run, plain), PolicyOperator.load(run, plain)
    observation, _ = plain.reset(seed=0)
    a, b = operator.act(observation), again.act(observation)
    assert a.shape == plain.action_space.shape and np.array_equal(a, b)
    assert json.loads((run / "evaluations.json").read_text())[-1]["timesteps"] == 300
    plain.close()


def test_goal_conditioning_is_refused_where_it_means_nothing() -> None:
    her = _her().hyperparams
    with pytest.raises(ValueError, match="unknown goal_reward 'shaped'"):
        TrainConfig("TeleCoop/ViaPointReach-v1", "sac", {}, {**her, "goal_reward": "shaped"})
    with pytest.raises(ValueError, match="none of them goes with it"):
        TrainConfig("TeleCoop/ViaPointReach-v1", "sac", {}, {**her, "residual_scale": 0.04})
    with pytest.raises(ValueError, match="it needs goal_reward"):
        TrainConfig("TeleCoop/ViaPointReach-v1", "sac", {}, {k: v for k, v in her.items() if k != "goal_reward"})
    with pytest.raises(ValueError, match="learning_starts must exceed an episode's 200 decisions"):
        TrainConfig("TeleCoop/ViaPointReach-v1", "sac", {}, {**her, "learning_starts": 200})
    with pytest.raises(ValueError, match="off-policy"):
        TrainConfig("TeleCoop/ViaPointReach-v1", "ppo", {}, {"goal_reward": "sparse", "replay_buffer_class": "HerReplayBuffer"})
    config = TrainConfig("TeleCoop/DrillWood-v1", "sac", {}, {"goal_reward": "sparse"})
    with pytest.raises(ValueError, match="has no goal"):
        training_env(config, 0)
