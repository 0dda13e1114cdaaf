"""TeleCoop: Gymnasium environments for dual-arm tele-cooperation with interaction control.

Sub-packages: ``core`` (the base env and its 1 kHz loop), ``teleop`` (channel, actions,
haptic master, operator link), ``physics`` (drilling, materials, workpieces) and
``tasks`` (one env per file). Importing this package registers the environments (string entry points, so
``gymnasium.make`` and ``gymnasium.make_vec`` work; ``make_vec`` steps the envs in threads
by default, :class:`ThreadedVectorEnv`)::

    import gymnasium as gym
    import telecoop_envs  # noqa: F401

    env = gym.make("TeleCoop/ViaPointReach-v0", controller="ic")
    envs = gym.make_vec("TeleCoop/ViaPointReach-v0", num_envs=4)
"""

from __future__ import annotations

import gymnasium as gym

from telecoop_envs.core import TeleCoopEnv, unwrap
from telecoop_envs.core.threaded_vector_env import ThreadedVectorEnv, vector_entry_point
from telecoop_envs.tasks import DrillingEnv, ViaPointReachEnv

# id -> (entry point, episode length in steps, default kwargs)
ENVIRONMENTS = {
    "TeleCoop/ViaPointReach-v0": ("telecoop_envs.tasks.via_point_reach:ViaPointReachEnv", 200, {}),
    "TeleCoop/DrillWood-v0": ("telecoop_envs.tasks.drilling:DrillingEnv", 250, {"material": "wood"}),
    "TeleCoop/DrillPLA-v0": ("telecoop_envs.tasks.drilling:DrillingEnv", 250, {"material": "pla"}),
    "TeleCoop/DrillCarton-v0": ("telecoop_envs.tasks.drilling:DrillingEnv", 250, {"material": "carton"}),
    "TeleCoop/GuidedDrill-v0": ("telecoop_envs.tasks.guided_drill:GuidedDrillEnv", 400, {}),
    "TeleCoop/HumanHeldDrill-v0": ("telecoop_envs.tasks.human_held_drill:HumanHeldDrillEnv", 800, {}),
    "TeleCoop/BoxLoading-v0": ("telecoop_envs.tasks.box_loading:BoxLoadingEnv", 600, {}),
}

for _env_id, (_entry_point, _steps, _kwargs) in ENVIRONMENTS.items():
    if _env_id not in gym.registry:
        gym.register(
            id=_env_id, entry_point=_entry_point, vector_entry_point=vector_entry_point(_env_id), max_episode_steps=_steps,
            kwargs=_kwargs,
        )  # fmt: skip

__all__ = ["ENVIRONMENTS", "DrillingEnv", "TeleCoopEnv", "ThreadedVectorEnv", "ViaPointReachEnv", "unwrap"]
