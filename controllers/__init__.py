"""Interaction controllers for the Panda: FIC, IC and OSC, robot model, via-point paths."""

from controllers.fic import FICAxisParams
from controllers.impedance import (
    CriticallyDampedImpedanceController,
    FractalImpedanceController,
    ImpedanceController,
    TaskSpaceImpedanceController,
)
from controllers.operational_space import OperationalSpaceController
from controllers.params import ControllerParams, NullSpaceParams, TaskSpaceGains, TorqueLimits
from controllers.registry import CONTROLLERS, make_controller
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
    "OperationalSpaceController",
    "RobotState",
    "TaskReference",
    "TaskSpaceGains",
    "TaskSpaceImpedanceController",
    "TorqueLimits",
    "TrajectoryLimits",
    "ViaPointTrajectory",
    "make_controller",
]
