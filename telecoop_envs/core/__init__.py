"""The env's core: the base env and its 1 kHz loop, scene, robot state, sensors, passivity
observer, observation layout and the tick-model contract."""

from telecoop_envs.core.divergence import DivergenceDetector
from telecoop_envs.core.env import EnvState, TeleCoopEnv, default_workspace, unwrap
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
    "EnvState",
    "FlangeWrenchSensors",
    "MujocoRobotState",
    "Observation",
    "ObservationField",
    "ObservationLayout",
    "PassivityObserver",
    "Scene",
    "SceneConfig",
    "StepNoise",
    "TeleCoopEnv",
    "TickModel",
    "build_scene",
    "default_workspace",
    "unwrap",
]
