"""The envs a training run learns on: each one ``gym.make`` of the run's id as the policy
sees it, in a ``Monitor``, vectorised in threads or subprocesses, and normalised
(observations and rewards) when the run asks for it."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import gymnasium as gym

import telecoop_envs  # noqa: F401  (registers the environments)
from learned_operators.config import TrainConfig
from learned_operators.policy_input import PolicyInputWrapper


def make_env(env_id: str, policy_input: dict[str, Any] | None = None, **kwargs: Any) -> gym.Env:
    """``gym.make`` of a TeleCoop id with ``kwargs``, as the policy sees it when
    ``policy_input`` (:class:`~learned_operators.policy_input.PolicyInput`'s keyword
    arguments) is given. A subprocess worker unpickles this function, which imports this
    module and so registers the ids there too."""
    env = gym.make(env_id, **kwargs)
    return env if policy_input is None else PolicyInputWrapper(env, env_id, **policy_input)


def training_env(config: TrainConfig, rank: int) -> gym.Env:
    """Training env ``rank`` (its kwargs :meth:`TrainConfig.worker_env_kwargs`), as SB3's
    ``make_vec_env`` builds one: its action space seeded ``seed + rank``, in a ``Monitor``."""
    from stable_baselines3.common.monitor import Monitor

    policy_input = config.policy_input_kwargs if config.shapes_policy_input else None
    env = make_env(config.env_id, policy_input, **config.worker_env_kwargs(rank))
    env.action_space.seed(config.seed + rank)
    return Monitor(env)


def _subproc_vec_env() -> type:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    return SubprocVecEnv


def _threaded_vec_env() -> type:
    from learned_operators.threaded_vec_env import ThreadedVecEnv

    return ThreadedVecEnv


def _ray_vec_env() -> type:
    from learned_operators.ray_vec_env import RayVecEnv

    return RayVecEnv


# the config's vec_env -> its SB3 VecEnv class (imported when asked for: SB3 is the train extra's)
VEC_ENVS: dict[str, Callable[[], type]] = {"subproc": _subproc_vec_env, "threaded": _threaded_vec_env, "ray": _ray_vec_env}


def vectorised_envs(config: TrainConfig, gamma: float) -> Any:
    """The run's ``n_envs`` training envs as one SB3 ``VecEnv`` (one env: ``DummyVecEnv``;
    several: ``config.vec_env``'s class), seeded by the run's seed, wrapped in
    ``VecNormalize`` (observations and rewards, discounted with ``gamma``) when the run
    normalises."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

    n_envs, normalize = int(config.hyperparams.get("n_envs", 1)), bool(config.hyperparams.get("normalize", True))
    vec_cls = VEC_ENVS[config.vec_env]() if n_envs > 1 else DummyVecEnv
    venv: VecEnv = vec_cls([functools.partial(training_env, config, rank) for rank in range(n_envs)])
    venv.seed(config.seed)
    return VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=gamma) if normalize else venv
