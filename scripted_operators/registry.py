"""Which scripted operator drives which registered env (via-point action mode)."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym

from scripted_operators.carry_operator import CarryOperator
from scripted_operators.drilling_operator import DrillingOperator
from scripted_operators.guided_drill_operator import GuidedDrillOperator
from scripted_operators.via_point_reach_operator import ViaPointReachOperator
from telecoop_envs.teleop.operator_view import Operator

SCRIPTED_OPERATORS: dict[str, Callable[[gym.Env], Operator]] = {
    "TeleCoop/ViaPointReach-v0": ViaPointReachOperator,
    "TeleCoop/DrillWood-v0": DrillingOperator,
    "TeleCoop/DrillPLA-v0": DrillingOperator,
    "TeleCoop/DrillCarton-v0": DrillingOperator,
    "TeleCoop/GuidedDrill-v0": GuidedDrillOperator,
    "TeleCoop/HumanHeldDrill-v0": CarryOperator,
    "TeleCoop/BoxLoading-v0": CarryOperator,
}


def scripted_operator(env_id: str, env: gym.Env) -> Operator:
    """The scripted operator of ``env_id`` driving ``env`` (ValueError where none exists)."""
    if env_id not in SCRIPTED_OPERATORS:
        raise ValueError(f"no scripted operator for {env_id!r}; those with one: {sorted(SCRIPTED_OPERATORS)}")
    return SCRIPTED_OPERATORS[env_id](env)
