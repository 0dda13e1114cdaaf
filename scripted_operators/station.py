"""An operator's access to its env: the :class:`OperatorView`, nothing else."""

from __future__ import annotations

import gymnasium as gym

from telecoop_envs.core.env import TeleCoopEnv
from telecoop_envs.teleop.operator_view import OperatorView


def operator_view(env: gym.Env) -> OperatorView:
    """The operator's view of ``env`` (wrappers are looked through)."""
    task = env.unwrapped
    if not isinstance(task, TeleCoopEnv):
        raise TypeError(f"TeleCoop operators drive TeleCoop envs, got {type(task).__name__}")
    return task.operator_view()
