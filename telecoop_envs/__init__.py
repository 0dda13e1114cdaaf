"""TeleCoop: Gymnasium environments for dual-arm tele-cooperation with interaction control.

Floors, each importing only the ones below it: ``core`` (scene, robot state, sensors,
observation layout, tick-model contract), ``physics`` (drilling, materials, workpieces,
co-workers) and ``teleop`` (channel, actions, haptic master, operator link), then
:mod:`telecoop_envs.env` (the base env and its 1 kHz loop) and ``tasks`` (one env per
file). Importing this package registers the environments (string entry points, so
``gymnasium.make`` and ``gymnasium.make_vec`` work; ``make_vec`` steps the envs in threads
by default, :class:`ThreadedVectorEnv`). A task with a goal (ViaPointReach) is also a
goal-conditioned env for hindsight experience replay, :class:`GoalConditioned`::

    import gymnasium as gym
    import telecoop_envs  # registers the environments

    env = gym.make("TeleCoop/ViaPointReach-v0", controller="ic")
    envs = gym.make_vec("TeleCoop/ViaPointReach-v0", num_envs=4)
    goal_env = telecoop_envs.GoalConditioned(gym.make("TeleCoop/ViaPointReach-v1"), reward="sparse")
"""

from __future__ import annotations

import gymnasium as gym

from telecoop_envs.env import TeleCoopEnv, unwrap
from telecoop_envs.goal_conditioned import GoalConditioned
from telecoop_envs.tasks import DrillingEnv, ViaPointReachEnv
from telecoop_envs.threaded_vector_env import ThreadedVectorEnv, vector_entry_point

# The versioning rule (Gymnasium's): an id's -vN goes up whenever its reward, success or
# defaults change what a result means; every env's Version History says what changed. The
# v0 ids keep the first version's reward and success through kwargs, so that the results
# made with them (the paper's benchmarks, the shipped policies' evaluations) stay
# reproducible; what a new user or a learner should meet is v1.
V0: dict[str, object] = {"reward_type": "v0"}
# id -> (entry point, episode length in steps, default kwargs)
ENVIRONMENTS: dict[str, tuple[str, int, dict[str, object]]] = {
    "TeleCoop/ViaPointReach-v1": ("telecoop_envs.tasks.via_point_reach:ViaPointReachEnv", 200, {}),
    "TeleCoop/DrillWood-v1": ("telecoop_envs.tasks.drilling:DrillingEnv", 250, {"material": "wood"}),
    "TeleCoop/DrillPLA-v1": ("telecoop_envs.tasks.drilling:DrillingEnv", 250, {"material": "pla"}),
    "TeleCoop/DrillCarton-v1": ("telecoop_envs.tasks.drilling:DrillingEnv", 250, {"material": "carton", "target_depth": 0.003}),
    "TeleCoop/GuidedDrill-v1": ("telecoop_envs.tasks.guided_drill:GuidedDrillEnv", 400, {}),
    "TeleCoop/HumanHeldDrill-v1": ("telecoop_envs.tasks.human_held_drill:HumanHeldDrillEnv", 800, {}),
    "TeleCoop/BoxLoading-v1": ("telecoop_envs.tasks.box_loading:BoxLoadingEnv", 600, {}),
    "TeleCoop/ViaPointReach-v0": (
        "telecoop_envs.tasks.via_point_reach:ViaPointReachEnv", 200,
        {**V0, "success_rule": "at_step", "success_rotation_tolerance": 0.05},
    ),
    "TeleCoop/DrillWood-v0": ("telecoop_envs.tasks.drilling:DrillingEnv", 250, {**V0, "material": "wood"}),
    "TeleCoop/DrillPLA-v0": ("telecoop_envs.tasks.drilling:DrillingEnv", 250, {**V0, "material": "pla"}),
    "TeleCoop/DrillCarton-v0": ("telecoop_envs.tasks.drilling:DrillingEnv", 250, {**V0, "material": "carton"}),
    "TeleCoop/GuidedDrill-v0": ("telecoop_envs.tasks.guided_drill:GuidedDrillEnv", 400, dict(V0)),
    "TeleCoop/HumanHeldDrill-v0": ("telecoop_envs.tasks.human_held_drill:HumanHeldDrillEnv", 800, dict(V0)),
    "TeleCoop/BoxLoading-v0": ("telecoop_envs.tasks.box_loading:BoxLoadingEnv", 600, dict(V0)),
}  # fmt: skip


def env_family(env_id: str) -> str:
    """An env id without its version (``"TeleCoop/DrillWood-v1"`` -> ``"TeleCoop/DrillWood"``)."""
    name, _, version = env_id.rpartition("-v")
    return name if name and version.isdigit() else env_id


for _env_id, (_entry_point, _steps, _kwargs) in ENVIRONMENTS.items():
    if _env_id not in gym.registry:
        gym.register(
            id=_env_id, entry_point=_entry_point, vector_entry_point=vector_entry_point(_env_id), max_episode_steps=_steps,
            kwargs=_kwargs,
        )  # fmt: skip

__all__ = ["ENVIRONMENTS", "DrillingEnv", "GoalConditioned", "TeleCoopEnv", "ThreadedVectorEnv", "ViaPointReachEnv", "env_family", "unwrap"]
