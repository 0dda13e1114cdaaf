"""Scripted operators: agents that drive an environment the way the paper's operators did."""

from scripted_operators.carry_operator import CarryCommand, CarryOperator
from scripted_operators.crossover_drilling_operator import CrossoverDrillingOperator, CrossoverParams, RegressingCrossoverDrillingOperator
from scripted_operators.drilling_operator import DrillingCommand, DrillingOperator
from scripted_operators.guided_drill_operator import GuidedDrillOperator, SlowDescentGuidedDrillOperator
from scripted_operators.haptic_drilling_operator import HapticDrillingOperator
from scripted_operators.placing_carry_operator import PlacingCarryOperator
from scripted_operators.via_point_reach_operator import AnticipatingReachOperator, PointingReachOperator, ViaPointReachOperator

__all__ = [
    "AnticipatingReachOperator",
    "CarryCommand",
    "CarryOperator",
    "CrossoverDrillingOperator",
    "CrossoverParams",
    "DrillingCommand",
    "DrillingOperator",
    "GuidedDrillOperator",
    "HapticDrillingOperator",
    "PlacingCarryOperator",
    "PointingReachOperator",
    "RegressingCrossoverDrillingOperator",
    "SlowDescentGuidedDrillOperator",
    "ViaPointReachOperator",
]
