"""Demonstrations: a scripted operator's decisions, recorded as the policy would make them,
and behaviour cloning of them into a PPO policy before its RL starts.

Why: on ViaPointReach the gain a learned operator can make over the scripted one lies in
anticipating the target switches (docs/learned_operators.md), a move of 8-10 standard
deviations of the residual's exploration noise that PPO's small steps did not find in
40k decisions. A demonstrator that anticipates (``AnticipatingReachOperator``) shows
the move; cloning it starts the policy there, and RL then refines it on the task's
reward. This is the demonstration-augmented policy gradient of Rajeswaran et al. (RSS
2018), with plain behaviour cloning as its pretraining stage; where the policy ends up
above the demonstrator, that part is RL's.

A run's ``hyperparams.demonstrations`` (:class:`DemonstrationConfig`) names the
demonstrator and how much to record. The recording goes through the run's own
:class:`~learned_operators.policy_input.PolicyInput`: the same observation fields, the
same held decisions (the demonstrator's action at each decision is held, as the policy's
would be) and, for a residual run, the demonstrator's action expressed as a correction of
the scripted operator's (:meth:`~learned_operators.policy_input.PolicyInput.policy_action_for`).
"""

from __future__ import annotations

import json
import pathlib
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from learned_operators.config import DemonstrationConfig, TrainConfig
from learned_operators.datasets import load_dataset_for, recorded_episodes
from learned_operators.policy_input import PolicyInput
from learned_operators.seeds import DEMONSTRATION_SEED
from scripted_operators.registry import named_operator


@dataclass(frozen=True)
class Demonstrations:
    """Recorded decisions, in the order played.

    Attributes:
        observations: (N, d) the policy's observation at each decision (not normalised).
        actions: (N, m) the demonstrator's decision in the policy's action space.
        rewards: (N,) the env's reward summed over each decision's held steps.
        episode: (N,) the index of the episode each decision belongs to.
        returns: (E,) each episode's undiscounted return.
    """

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    episode: np.ndarray
    returns: np.ndarray

    def discounted_returns(self, rewards: np.ndarray, gamma: float) -> np.ndarray:
        """(N,) each decision's discounted return to its episode's end, of ``rewards``
        (one per decision); Monte Carlo, so it stops where the episode does."""
        out, following = np.empty(len(rewards)), 0.0
        for i in range(len(rewards) - 1, -1, -1):
            last = i == len(rewards) - 1 or self.episode[i + 1] != self.episode[i]
            following = float(rewards[i]) + (0.0 if last else gamma * following)
            out[i] = following
        return out


class _Recorder:
    """The decisions of a run's demonstrations, as its policy would see and make them."""

    def __init__(self) -> None:
        self.observations: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []
        self.rewards: list[float] = []
        self.episode: list[int] = []
        self.returns: list[float] = []

    def play(self, env: gym.Env, seen_by: PolicyInput, seed: int, demonstrated: Any, noise: float, replayed: bool) -> None:
        """One episode from ``seed``: ``demonstrated(observation)`` is the demonstrator's env
        action, labelled as the policy's decision at each of its decisions. Live
        (``replayed`` False), the decision is held and executed with ``noise``; replayed, the
        demonstrated action itself is executed, so the env revisits the recorded states."""
        observation, _ = env.reset(seed=seed)
        seen_by.reset()
        space, rng = seen_by.action_space, np.random.default_rng(seed)
        executed, total, done = np.zeros(space.shape or (), dtype=np.float32), 0.0, False
        while not done:
            privileged = env.unwrapped.privileged_observation() if seen_by.privileged_size else None  # type: ignore[attr-defined]
            seen = seen_by.observe(observation, privileged)
            action = demonstrated(observation)
            if seen_by.decides:
                decision = seen_by.policy_action_for(action)
                perturbation = rng.normal(0.0, noise, decision.shape) if noise > 0.0 else 0.0
                executed = np.clip(decision + perturbation, space.low, space.high).astype(np.float32)
                self.observations.append(seen)
                self.actions.append(decision)
                self.rewards.append(0.0)
                self.episode.append(len(self.returns))
            observation, reward, terminated, truncated, _ = env.step(action if replayed else seen_by.action(executed))
            self.rewards[-1] += float(reward)
            total += float(reward)
            done = terminated or truncated
        self.returns.append(total)

    def take(self, seen_by: PolicyInput, observations: np.ndarray, actions: np.ndarray, rewards: np.ndarray) -> None:
        """One recorded episode as it was: ``observations`` (T + 1), ``actions`` and
        ``rewards`` (T), seen and labelled through ``seen_by``, with no env stepped."""
        seen_by.reset()
        for observation, action, reward in zip(observations[:-1], actions, rewards, strict=True):
            seen = seen_by.observe(observation)
            if seen_by.decides:
                self.observations.append(seen)
                self.actions.append(seen_by.policy_action_for(action))
                self.rewards.append(0.0)
                self.episode.append(len(self.returns))
            self.rewards[-1] += float(reward)
        self.returns.append(float(np.sum(rewards)))

    def demonstrations(self) -> Demonstrations:
        return Demonstrations(
            np.asarray(self.observations), np.asarray(self.actions, dtype=np.float32), np.asarray(self.rewards),
            np.asarray(self.episode), np.asarray(self.returns),
        )  # fmt: skip


def record(env_id: str, env_kwargs: list[dict[str, Any]], policy_input: dict[str, Any], config: DemonstrationConfig) -> Demonstrations:
    """Play ``config.episodes`` episodes of the demonstrator under each of ``env_kwargs``
    (seeds 5000... for each), seen and held through :class:`PolicyInput` with
    ``policy_input`` as its keyword arguments, each executed decision with
    ``config.noise``; with ``config.dataset``, replay its first ``config.episodes``
    episodes instead (:func:`replay_dataset`)."""
    if config.dataset is not None:
        return replay_dataset(env_id, env_kwargs[0] if env_kwargs else {}, policy_input, config)
    assert config.operator is not None
    recorder = _Recorder()
    for kwargs in env_kwargs:
        for seed in range(DEMONSTRATION_SEED, DEMONSTRATION_SEED + config.episodes):
            env = gym.make(env_id, **kwargs)
            seen_by = PolicyInput(env, env_id, **policy_input)
            demonstrator = named_operator(config.operator, env, **config.operator_kwargs)
            recorder.play(env, seen_by, seed, demonstrator.act, config.noise, replayed=False)
            env.close()
    return recorder.demonstrations()


def replay_dataset(env_id: str, env_kwargs: dict[str, Any], policy_input: dict[str, Any], config: DemonstrationConfig) -> Demonstrations:
    """The first ``config.episodes`` episodes of the Minari dataset ``config.dataset``
    (recorded on ``env_id``, with the spaces of ``env_id`` made with ``env_kwargs``),
    replayed from their seeds in the env the dataset recovers, seen through
    :class:`PolicyInput`; the recorded actions are the demonstrated ones.
    ValueError if the replay leaves the recorded observations (a dataset recorded on
    another machine or library version can: contact amplifies round-off). With
    ``config.replay`` False the recorded observations are taken as they are."""
    assert config.dataset is not None
    dataset = load_dataset_for(config.dataset, env_id, env_kwargs)
    recorder = _Recorder()
    for index, episode in enumerate(recorded_episodes(dataset)):
        if index == config.episodes:
            break
        env = dataset.recover_environment()
        if not config.replay:
            seen_by = PolicyInput(env, env_id, **policy_input)
            if seen_by.privileged_size:
                raise ValueError("demonstrations.replay = false gives no privileged observations: train without the privileged critic")
            recorder.take(seen_by, episode.observations, episode.actions, episode.rewards)
            env.close()
            continue
        step = iter(range(len(episode.actions)))

        def demonstrated(observation: np.ndarray, episode: Any = episode, step: Any = step) -> np.ndarray:
            k = next(step)
            if not np.allclose(observation, episode.observations[k], rtol=1e-6, atol=1e-9):
                raise ValueError(f"replaying {config.dataset!r} (seed {episode.seed}) left its recorded states at step {k}")
            return np.asarray(episode.actions[k])

        recorder.play(env, PolicyInput(env, env_id, **policy_input), episode.seed, demonstrated, 0.0, replayed=True)
        env.close()
    if not recorder.returns:
        raise ValueError(f"the dataset {config.dataset!r} has no episodes")
    return recorder.demonstrations()


def _explained(prediction: np.ndarray, target: np.ndarray) -> float:
    """The share of ``target``'s variance (summed over its components) that ``prediction`` explains."""
    variance = float(np.sum(np.var(target, axis=0)))
    return float("nan") if variance == 0.0 else 1.0 - float(np.sum(np.mean((prediction - target) ** 2, axis=0))) / variance


def clone(model: Any, normalizer: Any, demonstrations: Demonstrations, config: DemonstrationConfig, seed: int) -> dict[str, Any]:
    """Behaviour-clone ``demonstrations`` into the PPO ``model``: its action's mean is
    fitted to the demonstrated decisions and its critic to their discounted returns
    (mean squared errors, Adam; the exploration noise is left as configured). With a
    ``normalizer`` (the run's ``VecNormalize``), its observation and return statistics are
    first updated from the recording, so that the clone sees its input as training will.
    Returns the fit's summary: the share of the decisions' variance the clone explains on
    the fitted and on the held-out episodes, and the demonstrator's mean return."""
    import torch

    observations, gamma = demonstrations.observations, float(model.gamma)
    rewards = demonstrations.rewards
    if normalizer is not None:
        normalizer.obs_rms.update(observations)
        running = np.empty(len(rewards))  # the discounted running return VecNormalize scales rewards by
        for i, reward in enumerate(rewards):
            continues = i > 0 and demonstrations.episode[i] == demonstrations.episode[i - 1]
            running[i] = (gamma * running[i - 1] if continues else 0.0) + reward
        normalizer.ret_rms.update(running)
        observations = normalizer.normalize_obs(observations)
        rewards = normalizer.normalize_reward(rewards)
    values = demonstrations.discounted_returns(rewards, gamma)
    episodes = int(demonstrations.episode.max()) + 1
    held_out = np.random.default_rng(seed).permutation(episodes)[: int(config.holdout * episodes)]
    fit = ~np.isin(demonstrations.episode, held_out)

    policy = model.policy
    policy.set_training_mode(True)
    x = torch.as_tensor(observations, dtype=torch.float32)
    y = torch.as_tensor(demonstrations.actions, dtype=torch.float32)
    v = torch.as_tensor(values, dtype=torch.float32)
    trained = [p for name, p in policy.named_parameters() if name != "log_std"]
    optimiser = torch.optim.Adam(trained, lr=config.learning_rate)
    generator = torch.Generator().manual_seed(seed)
    rows = torch.as_tensor(np.flatnonzero(fit))
    for _ in range(config.epochs):
        for batch in rows[torch.randperm(len(rows), generator=generator)].split(config.batch_size):
            mean = policy.get_distribution(x[batch]).distribution.mean
            loss = torch.mean((mean - y[batch]) ** 2) + torch.mean((policy.predict_values(x[batch]).flatten() - v[batch]) ** 2)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
    policy.set_training_mode(False)
    with torch.no_grad():
        predicted = policy.get_distribution(x).distribution.mean.numpy()
        predicted_values = policy.predict_values(x).flatten().numpy()
    return {
        "demonstrator": asdict(config),
        "decisions": len(observations),
        "demonstrator_mean_return": float(np.mean(demonstrations.returns)),
        "actions_explained_fit": _explained(predicted[fit], demonstrations.actions[fit]),
        "actions_explained_held_out": _explained(predicted[~fit], demonstrations.actions[~fit]) if (~fit).any() else None,
        "values_explained_fit": _explained(predicted_values[fit], values[fit]),
        "values_explained_held_out": _explained(predicted_values[~fit], values[~fit]) if (~fit).any() else None,
    }


def pretrain(config: TrainConfig, model: Any, normalizer: Any, out: pathlib.Path) -> None:
    """Record ``config.demonstrations`` under every env variant of the run, behaviour-clone
    them into ``model`` (:func:`clone`) and write the
    fit's summary to ``pretraining.json``."""
    demonstrations = config.demonstrations
    assert demonstrations is not None
    recorded = record(config.env_id, config.evaluation_env_kwargs, config.policy_input_kwargs, demonstrations)
    summary = clone(model, normalizer, recorded, demonstrations, config.seed)
    (out / "pretraining.json").write_text(json.dumps(summary, indent=1))
