"""PPO's actor-critic with a privileged critic: the critic sees task state the actor cannot.

Why: in a task whose future is drawn at random (ViaPointReach's next targets), much of the
return to come depends on draws no operator can observe. A critic that cannot see them
explains little of the return's variance, so the advantages PPO follows are mostly noise
(measured: explained variance under 0.3 for the first 35k steps, docs/learned_operators.md).
Giving the critic those draws (the env's ``privileged_observation()``) is the
asymmetric actor-critic of Pinto et al. (RSS 2018), and, for draws that are inputs to
the env rather than its state, the input-driven baseline of Mao et al. (ICLR 2019):
the policy gradient stays unbiased, since the actor's distribution does not depend on
them, and its variance drops.

The observation the policy gets is the actor's observation followed by the privileged
entries. The critic reads all of it; the actor reads it through :class:`ActorView`,
which zeroes the privileged entries, so no weight of the actor ever sees them (their
gradient is zero too). When the policy acts (``PolicyOperator``) the privileged entries
are zeros: the same actions, and nothing an operator could not know.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor


class ActorView(BaseFeaturesExtractor):
    """The flat observation with every entry from ``actor_observation_dim`` on set to zero."""

    def __init__(self, observation_space: gym.spaces.Box, actor_observation_dim: int) -> None:
        size = int(observation_space.shape[0])
        if not 0 < actor_observation_dim <= size:
            raise ValueError(f"actor_observation_dim must be in (0, {size}], got {actor_observation_dim}")
        super().__init__(observation_space, features_dim=size)
        self.mask: torch.Tensor
        self.register_buffer("mask", (torch.arange(size) < actor_observation_dim).to(torch.float32))

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return torch.flatten(observations, start_dim=1) * self.mask


class PrivilegedCriticPolicy(ActorCriticPolicy):
    """:class:`ActorCriticPolicy` whose actor sees the first ``actor_observation_dim``
    entries of the observation and whose critic sees all of them (separate feature
    extractors; every other argument as SB3's)."""

    def __init__(self, *args: Any, actor_observation_dim: int, **kwargs: Any) -> None:
        self.actor_observation_dim = int(actor_observation_dim)
        kwargs["share_features_extractor"] = False
        super().__init__(*args, **kwargs)
        self.pi_features_extractor = ActorView(self.observation_space, self.actor_observation_dim)  # type: ignore[arg-type]
        self.features_extractor = self.pi_features_extractor

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "actor_observation_dim": self.actor_observation_dim}
