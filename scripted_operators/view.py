"""An operator's access to its env: the :class:`OperatorView`, nothing else."""

from __future__ import annotations

import gymnasium as gym

from telecoop_envs.env import TeleCoopEnv, unwrap
from telecoop_envs.teleop.operator_view import OperatorView


def operator_view(env: gym.Env) -> OperatorView:
    """The operator's view of ``env`` (wrappers are looked through)."""
    return unwrap(env, TeleCoopEnv).operator_view()
