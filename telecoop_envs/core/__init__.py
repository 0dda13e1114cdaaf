"""The ground floor the rest of the env builds on (``physics``, ``teleop`` and the base env
above them): the scene, robot state, sensors, passivity observer, divergence detector,
observation layout, per-step noise and the tick-model contract. Nothing here imports the
floors above."""

from telecoop_envs.core.divergence import DivergenceDetector
from telecoop_envs.core.ft_sensors import FlangeWrenchSensors
from telecoop_envs.core.observations import Observation, ObservationField, ObservationLayout
from telecoop_envs.core.passivity_observer import ArmPortInputs, PassivityObserver
from telecoop_envs.core.robot_state import MujocoRobotState
from telecoop_envs.core.scene import ARM_NAMES, TABLE_TOP_HEIGHT, ArmHandles, Scene, SceneConfig, build_scene
from telecoop_envs.core.step_noise import StepNoise
from telecoop_envs.core.tick_model import TickModel

__all__ = [
    "ARM_NAMES",
    "TABLE_TOP_HEIGHT",
    "ArmHandles",
    "ArmPortInputs",
    "DivergenceDetector",
    "FlangeWrenchSensors",
    "MujocoRobotState",
    "Observation",
    "ObservationField",
    "ObservationLayout",
    "PassivityObserver",
    "Scene",
    "SceneConfig",
    "StepNoise",
    "TickModel",
    "build_scene",
]
