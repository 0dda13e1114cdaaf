"""A GUI-style via-point operator for ``TeleCoop/ViaPointReach-v0``.

It reads the targets from the observation (the same one a learned policy gets) and asks
for them as via-points: in absolute mode it sends the target itself, in delta mode it
steps the set-point toward the target, one clipped step per action. The orientation
fields of the observation are rotation vectors from the nominal tool orientation.

:class:`AnticipatingReachOperator` also heads for the target box's centre shortly before
each switch: a reference for what anticipating the switches is worth (the learned
operators' target, docs/learned_operators.md).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from controllers.so3 import rotvec_to_matrix
from scripted_operators.view import operator_view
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
        self._task = view.task
        self._arms = view.task.arm_names
        self._nominal = view.nominal_rotations

    def _poses(self, observation: Observation, kind: str) -> tuple[np.ndarray, np.ndarray]:
        get = self._layout.get
        position = np.stack([get(observation, f"{arm}/{kind}_pos") for arm in self._arms])
        rotation = np.stack(
            [rotvec_to_matrix(get(observation, f"{arm}/{kind}_rot")) @ self._nominal[i] for i, arm in enumerate(self._arms)]
        )
        return position, rotation

    def goal(self, observation: Observation) -> tuple[np.ndarray, np.ndarray]:
        """The poses to ask for, per arm: positions (world, m) and rotation matrices. Here
        the observed targets."""
        return self._poses(observation, "target")

    def act(self, observation: Observation) -> np.ndarray:
        target_pos, target_rot = self.goal(observation)
        setpoint_pos, setpoint_rot = self._poses(observation, "setpoint")
        tool = np.stack([self._layout.get(observation, f"{arm}/tool_command")[0] for arm in self._arms])
        return self._action_map.encode(target_pos, target_rot, tool, setpoint_pos, setpoint_rot)


class AnticipatingReachOperator(ViaPointReachOperator):
    """The scripted operator that, in the last ``lead_time`` s before each switch (by the
    observed ``time_to_switch``), asks for a point ``blend`` of the way from each target to
    the centre of its arm's target box, where the next target is expected.

    Args:
        env: a ViaPointReach env.
        lead_time: how long before a switch it starts heading for the centre, s (>= 0).
        blend: how far toward the centre, 0 (the plain scripted operator) to 1.
    """

    def __init__(self, env: gym.Env, lead_time: float = 0.6, blend: float = 1.0) -> None:
        super().__init__(env)
        if not (np.isfinite(lead_time) and lead_time >= 0.0):
            raise ValueError(f"lead_time must be finite and >= 0 s, got {lead_time}")
        if not (np.isfinite(blend) and 0.0 <= blend <= 1.0):
            raise ValueError(f"blend must be in [0, 1], got {blend}")
        self.lead_time, self.blend = float(lead_time), float(blend)
        self._box_centres = np.asarray(self._task.target_box_centres)

    def goal(self, observation: Observation) -> tuple[np.ndarray, np.ndarray]:
        position, rotation = super().goal(observation)
        if self._layout.get(observation, "time_to_switch")[0] < self.lead_time:
            position = (1.0 - self.blend) * position + self.blend * self._box_centres
        return position, rotation


class PointingReachOperator(ViaPointReachOperator):
    """The scripted operator that points rather than places: it asks for the point ``past``
    metres beyond each target along the line from the TCP through it (clipped to the
    workspace box by the action map), with the target's orientation. A probe of what a
    policy whose set-points sit on the box's faces gets (``benchmarks.reach_miss``): each
    action is the goal of a speed-limited via-point path (``trajectory_limits``), so a goal
    past the target moves the reference toward it as fast as a goal on it does, until the
    reference gets there and carries on.

    Args:
        env: a ViaPointReach env.
        past: how far beyond the target to ask, m (>= 0; 0 is the plain scripted operator).
    """

    def __init__(self, env: gym.Env, past: float = 0.3) -> None:
        super().__init__(env)
        if not (np.isfinite(past) and past >= 0.0):
            raise ValueError(f"past must be finite and >= 0 m, got {past}")
        self.past = float(past)

    def goal(self, observation: Observation) -> tuple[np.ndarray, np.ndarray]:
        position, rotation = super().goal(observation)
        tcp = np.stack([self._layout.get(observation, f"{arm}/tcp_pos") for arm in self._arms])
        offset = position - tcp
        distance = np.linalg.norm(offset, axis=1, keepdims=True)
        direction = np.divide(offset, distance, out=np.zeros_like(offset), where=distance > 1e-9)
        return position + self.past * direction, rotation
