"""Interaction controllers for the Panda: FIC and IC, robot model, via-point paths."""

from controllers.fic import FICAxisParams
from controllers.impedance import (
    CONTROLLERS,
    CriticallyDampedImpedanceController,
    FractalImpedanceController,
    ImpedanceController,
    TaskSpaceImpedanceController,
    make_controller,
)
from controllers.params import ControllerParams, NullSpaceParams, TaskSpaceGains, TorqueLimits
from controllers.state import RobotState, TaskReference
from controllers.trajectory import TrajectoryLimits, ViaPointTrajectory

__all__ = [
    "CONTROLLERS",
    "ControllerParams",
    "CriticallyDampedImpedanceController",
    "FICAxisParams",
    "FractalImpedanceController",
    "ImpedanceController",
    "NullSpaceParams",
    "RobotState",
    "TaskReference",
    "TaskSpaceGains",
    "TaskSpaceImpedanceController",
    "TorqueLimits",
    "TrajectoryLimits",
    "ViaPointTrajectory",
    "make_controller",
]
