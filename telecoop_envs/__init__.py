"""TeleCoop: Gymnasium environments for dual-arm tele-cooperation with interaction control.

Importing this package registers the environments (string entry points, so
``gymnasium.make`` and ``gymnasium.make_vec`` work)::

    import gymnasium as gym
    import telecoop_envs  # noqa: F401

    env = gym.make("TeleCoop/ViaPointReach-v0", controller="ic")
"""

from __future__ import annotations

import gymnasium as gym

from telecoop_envs.base_env import TeleCoopEnv
from telecoop_envs.tasks.via_point_reach import ViaPointReachEnv

# id -> (entry point, episode length in steps)
ENVIRONMENTS = {
    "TeleCoop/ViaPointReach-v0": ("telecoop_envs.tasks.via_point_reach:ViaPointReachEnv", 200),
}

for _env_id, (_entry_point, _steps) in ENVIRONMENTS.items():
    if _env_id not in gym.registry:
        gym.register(id=_env_id, entry_point=_entry_point, max_episode_steps=_steps)

__all__ = ["ENVIRONMENTS", "TeleCoopEnv", "ViaPointReachEnv"]
