"""Operators by name, one per episode: the env's scripted operator, a random one, a named
scripted operator or a trained policy (a shipped one or a run folder)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from learned_operators.policy_operator import PolicyOperator
from scripted_operators.registry import OPERATORS_BY_NAME, named_operator, scripted_operator

OPERATOR_KINDS = ("scripted", "random")  # the names that are not a scripted operator's or a policy's


class RandomOperator:
    """Uniform random actions, from a generator seeded per episode."""

    def __init__(self, env: gym.Env, seed: int) -> None:
        space = env.action_space
        assert isinstance(space, gym.spaces.Box)
        self._space, self._rng = space, np.random.default_rng(seed)

    def act(self, observation: Any) -> np.ndarray:
        return self._rng.uniform(self._space.low, self._space.high).astype(np.float32)


def make_operator(name: str, env_id: str, env: gym.Env, seed: int) -> Any:
    """The operator called ``name`` for one episode of ``env`` (registered as ``env_id``) from
    ``seed``: ``scripted`` (the env's scripted operator), ``random`` (:class:`RandomOperator`
    seeded by ``seed``), a name of :data:`scripted_operators.registry.OPERATORS_BY_NAME`
    (with its default arguments), a shipped policy's name or a training run folder."""
    if name == "scripted":
        return scripted_operator(env_id, env)
    if name == "random":
        return RandomOperator(env, seed)
    if name in OPERATORS_BY_NAME:
        return named_operator(name, env)
    operator = PolicyOperator.load(name, env)
    if operator.config is not None and operator.config.env_id != env_id:
        raise ValueError(f"the policy {name!r} was trained on {operator.config.env_id}, not {env_id}")
    return operator
