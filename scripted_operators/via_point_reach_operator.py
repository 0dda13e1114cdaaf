"""A GUI-style via-point operator for ``TeleCoop/ViaPointReach-v0``.

It reads the targets from the observation (the same one a learned policy gets) and asks
for them as via-points: in absolute mode it sends the target itself, in delta mode it
steps the set-point toward the target, one clipped step per action. The orientation
fields of the observation are rotation vectors from the nominal tool orientation.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from controllers.so3 import rotvec_to_matrix
from scripted_operators.station import operator_view
from telecoop_envs.core.observations import Observation
from telecoop_envs.tasks.via_point_reach import ViaPointReachFacts


class ViaPointReachOperator:
    """Scripted operator: ``act(observation) -> action``."""

    def __init__(self, env: gym.Env) -> None:
        view = operator_view(env)
        if not isinstance(view.task, ViaPointReachFacts):
            raise TypeError(f"ViaPointReachOperator drives ViaPointReachEnv, got {type(env.unwrapped).__name__}")
        if view.haptic is not None:
            raise TypeError("ViaPointReachOperator sends via-points to both arms; the env is in haptic mode")
        self._layout = view.observation_layout
        self._action_map = view.action_map
        self._arms = view.task.arm_names
        self._nominal = view.nominal_rotations

    def _poses(self, observation: Observation, kind: str) -> tuple[np.ndarray, np.ndarray]:
        get = self._layout.get
        position = np.stack([get(observation, f"{arm}/{kind}_pos") for arm in self._arms])
        rotation = np.stack(
            [rotvec_to_matrix(get(observation, f"{arm}/{kind}_rot")) @ self._nominal[i] for i, arm in enumerate(self._arms)]
        )
        return position, rotation

    def act(self, observation: Observation) -> np.ndarray:
        target_pos, target_rot = self._poses(observation, "target")
        setpoint_pos, setpoint_rot = self._poses(observation, "setpoint")
        tool = np.stack([self._layout.get(observation, f"{arm}/tool_command")[0] for arm in self._arms])
        return self._action_map.encode(target_pos, target_rot, tool, setpoint_pos, setpoint_rot)
