"""Tasks: each a TeleCoopEnv subclass that adds props, goals, reward and termination."""

from telecoop_envs.tasks.drilling import DrillingEnv, DrillingFacts
from telecoop_envs.tasks.via_point_reach import ViaPointReachEnv, ViaPointReachFacts

__all__ = ["DrillingEnv", "DrillingFacts", "ViaPointReachEnv", "ViaPointReachFacts"]
