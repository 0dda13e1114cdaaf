"""Episodes of an operator on an env: one played to its end, and a score over the
selection seeds (the seeds a training run picks its checkpoint on)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from learned_operators.seeds import SELECTION_SEED
from telecoop_envs.teleop.operator_view import Operator


def play(env: gym.Env, operator: Any, seed: int) -> tuple[float, list[dict[str, Any]]]:
    """One episode of ``operator`` (reset first, when it has ``reset``) on ``env`` from
    ``seed``: its undiscounted return and its infos, one per step."""
    observation, _ = env.reset(seed=seed)
    if hasattr(operator, "reset"):
        operator.reset()
    infos, total, done = [], 0.0, False
    while not done:
        observation, reward, terminated, truncated, info = env.step(operator.act(observation))
        infos.append(info)
        total += float(reward)
        done = terminated or truncated
    return total, infos


def score(env_id: str, env_kwargs: dict[str, Any], operator_for: Callable[[gym.Env], Operator], episodes: int) -> tuple[float, float]:
    """Success rate (``info["is_success"]`` at the end) and mean undiscounted return over
    the selection seeds 1000..1000+episodes-1 (:mod:`learned_operators.seeds`), a fresh env and operator
    per episode."""
    successes, returns = [], []
    for seed in range(SELECTION_SEED, SELECTION_SEED + episodes):
        env = gym.make(env_id, **env_kwargs)
        total, infos = play(env, operator_for(env), seed)
        env.close()
        successes.append(bool(infos[-1].get("is_success", False)))
        returns.append(total)
    return float(np.mean(successes)), float(np.mean(returns))
