"""A trained stable-baselines3 policy behind the same ``act(observation)`` interface as the
scripted operators, so benchmarks can swap one for the other."""

from __future__ import annotations

import pathlib
from typing import Any

import numpy as np

from telecoop_envs.core.observations import Observation

ALGORITHMS = ("ppo", "sac")


def algorithm_class(name: str) -> Any:
    """The stable-baselines3 class for ``name`` ("ppo" or "sac")."""
    if name not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {name!r}; choose one of {ALGORITHMS}")
    try:
        import stable_baselines3
    except ImportError as exc:
        raise ImportError('learned operators need the train extra: pip install torch==2.13.0 -e ".[train]"') from exc
    return {"ppo": stable_baselines3.PPO, "sac": stable_baselines3.SAC}[name]


class PolicyOperator:
    """Operator that acts with a trained policy (deterministic actions by default)."""

    def __init__(self, model: Any, deterministic: bool = True) -> None:
        self.model = model
        self.deterministic = deterministic

    @classmethod
    def load(cls, path: str | pathlib.Path, algorithm: str = "sac", deterministic: bool = True) -> PolicyOperator:
        return cls(algorithm_class(algorithm).load(str(path), device="cpu"), deterministic)

    def act(self, observation: Observation) -> np.ndarray:
        action, _ = self.model.predict(observation, deterministic=self.deterministic)
        return np.asarray(action, dtype=np.float32)
