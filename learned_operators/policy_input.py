"""What a learned operator sees and how its action reaches the env.

Two choices of a training run, saved in its config and applied the same way in training
(as Gymnasium wrappers) and when the trained policy acts (:class:`PolicyInput`, used by
:class:`~learned_operators.policy_operator.PolicyOperator`):

- ``exclude``: observation fields the policy does not see (``fnmatch`` patterns over the
  env's field names, e.g. ``"*/setpoint_*"``). Why it matters: the set-point fields echo
  the policy's own last via-point (in absolute mode they equal the previous action for
  all but the steps where a new one arrives), so a policy can score well early on by
  copying them and then never moves (the copycat problem of imitation and of RL with
  action-echo features; measured on ViaPointReach, README).
- ``residual``: the policy's action is a correction added to the scripted operator's
  action, ``a_env = clip(a_scripted + residual_scale * a_policy, -1, 1)``. A policy that
  outputs zeros is the scripted operator, so training starts from its score and explores
  around it (residual policy learning: Silver et al. 2018, Johannink et al., ICRA 2019).
"""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from scripted_operators.registry import scripted_operator
from scripted_operators.station import operator_view
from telecoop_envs.core.observations import Observation, ObservationLayout


def selected_indices(layout: ObservationLayout, exclude: Sequence[str]) -> np.ndarray:
    """Flat indices of the fields no pattern of ``exclude`` matches (ValueError for a
    pattern that matches no field, or for one that leaves nothing)."""
    names = [f.name for f in layout.fields]
    for pattern in exclude:
        if not fnmatch.filter(names, pattern):
            raise ValueError(f"observation pattern {pattern!r} matches no field; the fields are {names}")
    kept = [n for n in names if not any(fnmatch.fnmatchcase(n, p) for p in exclude)]
    if not kept:
        raise ValueError(f"the patterns {list(exclude)} exclude every observation field")
    return np.concatenate([np.arange(layout.slices[n].start, layout.slices[n].stop) for n in kept])


class PolicyInput:
    """A run's observation selection and residual action for one env instance.

    Args:
        env: the env the policy acts in (flat observations).
        env_id: its registered id (names the scripted operator).
        exclude: observation field patterns the policy does not see.
        residual_scale: with a value > 0 the policy's action is a correction of this scale
            to the scripted operator's; 0 is no residual.
    """

    def __init__(self, env: gym.Env, env_id: str, exclude: Sequence[str] = (), residual_scale: float = 0.0) -> None:
        view = operator_view(env)
        if view.observation_layout.mode != "flat":
            raise ValueError('learned operators need obs_mode="flat"')
        if not (np.isfinite(residual_scale) and residual_scale >= 0.0):
            raise ValueError(f"residual_scale must be finite and >= 0, got {residual_scale}")
        self.indices = selected_indices(view.observation_layout, exclude)
        self.residual_scale = float(residual_scale)
        self._env, self._env_id = env, env_id
        self.scripted = scripted_operator(env_id, env) if self.residual_scale > 0.0 else None
        self._base = np.zeros(env.action_space.shape or (), dtype=np.float32)

    @property
    def observation_space(self) -> gym.spaces.Box:
        return gym.spaces.Box(-np.inf, np.inf, shape=(len(self.indices),), dtype=np.float64)

    def reset(self) -> None:
        """A new episode: a fresh scripted operator (as every benchmark uses one per episode)."""
        if self.scripted is not None:
            self.scripted = scripted_operator(self._env_id, self._env)

    def observe(self, observation: Observation) -> np.ndarray:
        """The policy's observation of the env's ``observation``; with a residual, the
        scripted operator's action for it is taken now (it acts once per observation)."""
        if self.scripted is not None:
            self._base = np.asarray(self.scripted.act(observation), dtype=np.float32)
        return np.asarray(observation)[self.indices]

    def action(self, policy_action: np.ndarray) -> np.ndarray:
        """The env's action for the policy's action on the last observed observation."""
        if self.scripted is None:
            return np.asarray(policy_action, dtype=np.float32)
        return np.clip(self._base + self.residual_scale * np.asarray(policy_action, dtype=np.float32), -1.0, 1.0)


class PolicyInputWrapper(gym.Wrapper):
    """The env as the policy sees it during training (:class:`PolicyInput`)."""

    def __init__(self, env: gym.Env, env_id: str, exclude: Sequence[str] = (), residual_scale: float = 0.0) -> None:
        super().__init__(env)
        self.policy_input = PolicyInput(env, env_id, exclude, residual_scale)
        self.observation_space = self.policy_input.observation_space

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        self.policy_input.reset()
        return self.policy_input.observe(observation), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(self.policy_input.action(action))
        return self.policy_input.observe(observation), reward, terminated, truncated, info
