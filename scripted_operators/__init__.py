"""Scripted operators: agents that drive an environment the way the paper's operators did."""

from scripted_operators.via_point_reach import ViaPointReachOperator

__all__ = ["ViaPointReachOperator"]
