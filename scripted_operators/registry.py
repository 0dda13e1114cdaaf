"""Which scripted operator drives which registered env (in the via-point modes, and in
haptic mode where the env has a scripted human at the master), and every scripted
operator by name (for configs that name one, e.g. a training run's demonstrator)."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym

from scripted_operators.carry_operator import CarryOperator
from scripted_operators.crossover_drilling_operator import CrossoverDrillingOperator, RegressingCrossoverDrillingOperator
from scripted_operators.drilling_operator import DrillingOperator
from scripted_operators.guided_drill_operator import GuidedDrillOperator, SlowDescentGuidedDrillOperator
from scripted_operators.haptic_drilling_operator import HapticDrillingOperator
from scripted_operators.placing_carry_operator import PlacingCarryOperator
from scripted_operators.via_point_reach_operator import AnticipatingReachOperator, PointingReachOperator, ViaPointReachOperator
from scripted_operators.view import operator_view
from telecoop_envs.teleop.operator_view import Operator

SCRIPTED_OPERATORS: dict[str, Callable[[gym.Env], Operator]] = {
    "TeleCoop/ViaPointReach-v1": ViaPointReachOperator,
    "TeleCoop/DrillWood-v1": DrillingOperator,
    "TeleCoop/DrillPLA-v1": DrillingOperator,
    "TeleCoop/DrillCarton-v1": DrillingOperator,
    "TeleCoop/GuidedDrill-v1": SlowDescentGuidedDrillOperator,  # 8/10 at the report seeds against the 2 cm/s descent's 7/10
    "TeleCoop/HumanHeldDrill-v1": PlacingCarryOperator,  # v1 asks the brick back within 1 cm: the placing carry does it
    "TeleCoop/BoxLoading-v1": PlacingCarryOperator,
    "TeleCoop/ViaPointReach-v0": ViaPointReachOperator,
    "TeleCoop/DrillWood-v0": DrillingOperator,
    "TeleCoop/DrillPLA-v0": DrillingOperator,
    "TeleCoop/DrillCarton-v0": DrillingOperator,
    "TeleCoop/GuidedDrill-v0": GuidedDrillOperator,
    "TeleCoop/HumanHeldDrill-v0": CarryOperator,
    "TeleCoop/BoxLoading-v0": CarryOperator,
}


# The scripted human at the master (action_mode="haptic"), per env.
HAPTIC_SCRIPTED_OPERATORS: dict[str, Callable[[gym.Env], Operator]] = {
    "TeleCoop/DrillWood-v1": HapticDrillingOperator,
    "TeleCoop/DrillPLA-v1": HapticDrillingOperator,
    "TeleCoop/DrillCarton-v1": HapticDrillingOperator,
    "TeleCoop/DrillWood-v0": HapticDrillingOperator,
    "TeleCoop/DrillPLA-v0": HapticDrillingOperator,
    "TeleCoop/DrillCarton-v0": HapticDrillingOperator,
}


def scripted_operators_for(action_mode: str) -> dict[str, Callable[[gym.Env], Operator]]:
    """The scripted operators, by env id, of an action mode: the haptic humans in haptic
    mode, the via-point operators in the via-point modes, none in shared mode (its action
    is a via-point operator's and a master's together, composed by the caller)."""
    if action_mode == "shared":
        return {}
    return HAPTIC_SCRIPTED_OPERATORS if action_mode == "haptic" else SCRIPTED_OPERATORS


def scripted_operator(env_id: str, env: gym.Env) -> Operator:
    """The scripted operator of ``env_id`` driving ``env`` in its action mode (ValueError
    where none exists)."""
    mode = operator_view(env).action_mode
    table = scripted_operators_for(mode)
    if env_id not in table:
        raise ValueError(f"no scripted operator for {env_id!r} in action_mode={mode!r}; those with one: {sorted(table)}")
    return table[env_id](env)


# Every scripted operator class by a name a config can hold; each takes the env first,
# then its own keyword arguments.
OPERATORS_BY_NAME: dict[str, Callable[..., Operator]] = {
    "via_point_reach": ViaPointReachOperator,
    "anticipating_reach": AnticipatingReachOperator,
    "pointing_reach": PointingReachOperator,
    "drilling": DrillingOperator,
    "guided_drill": GuidedDrillOperator,
    "slow_descent_guided_drill": SlowDescentGuidedDrillOperator,
    "carry": CarryOperator,
    "placing_carry": PlacingCarryOperator,
    "haptic_drilling": HapticDrillingOperator,
    "crossover_drilling": CrossoverDrillingOperator,
    "regressing_crossover_drilling": RegressingCrossoverDrillingOperator,
}


def named_operator(name: str, env: gym.Env, **kwargs: object) -> Operator:
    """The scripted operator called ``name`` (:data:`OPERATORS_BY_NAME`) driving ``env``
    with ``kwargs`` (ValueError for an unknown name or a keyword it does not take)."""
    if name not in OPERATORS_BY_NAME:
        raise ValueError(f"unknown scripted operator {name!r}; choose one of {sorted(OPERATORS_BY_NAME)}")
    try:
        return OPERATORS_BY_NAME[name](env, **kwargs)
    except TypeError as exc:
        raise ValueError(f"scripted operator {name!r}: {exc}") from exc
