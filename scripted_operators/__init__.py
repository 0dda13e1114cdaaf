"""Scripted operators: agents that drive an environment the way the paper's operators did."""

from scripted_operators.drilling import DrillingCommand, DrillingOperator
from scripted_operators.haptic_human import HapticDrillingOperator
from scripted_operators.via_point_reach import ViaPointReachOperator

__all__ = ["DrillingCommand", "DrillingOperator", "HapticDrillingOperator", "ViaPointReachOperator"]
