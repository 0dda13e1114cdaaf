"""What an operator may know about an env besides its observations.

A scripted operator plays the role of the person at the operator's station: it sees the
observation (delayed by the channel) and knows how its station is set up: the action
layout, the nominal tool orientations, the step time, the channel's nominal quality (a
person learns the loop's latency), the haptic master's mapping, and the task's fixed
facts (e.g. where the workpiece is secured). :class:`OperatorView` is that knowledge,
handed out by ``env.unwrapped.operator_view()``; operators read nothing else of the env.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from telecoop_envs.core.observations import Observation, ObservationLayout
from telecoop_envs.teleop.channel import ChannelConfig
from telecoop_envs.teleop.via_point_actions import ViaPointActionMap, WorkspaceBounds


@dataclass(frozen=True)
class HapticView:
    """The haptic station as its operator knows it.

    Attributes:
        arm_index: the replica arm the master drives.
        position_scale: replica displacement per master displacement while the grasp is
            pressed.
        device_workspace: half-extents of the box around the master's workspace, m.
        hand_reach: the hand target per unit of the translational action (3), m.
        setpoint_workspace: the box the driven arm's set-point is kept in (world frame, m).
    """

    arm_index: int
    position_scale: float
    device_workspace: np.ndarray
    hand_reach: np.ndarray
    setpoint_workspace: WorkspaceBounds


@dataclass(frozen=True)
class OperatorView:
    """An operator's knowledge of its station (see the module docstring).

    Attributes:
        observation_layout: names and slices of the observation (``layout.get(obs, name)``).
        action_map: encodes the via-point block of the action (the arms it covers).
        nominal_rotations: (n_arms, 3, 3) nominal tool orientation of each arm; observed
            orientations are rotation vectors from it.
        step_time: time per env step (per action), s.
        channel: the channel's nominal quality (delay, jitter, bandwidth, loss).
        haptic: the haptic station (haptic and shared modes), else None.
        task: the task's facts for its operator (a task-specific frozen dataclass), or None.
        action_mode: the env's action mode ("via_point", "via_point_impedance", "haptic"
            or "shared"): which station the operator sits at.
    """

    observation_layout: ObservationLayout
    action_map: ViaPointActionMap
    nominal_rotations: np.ndarray
    step_time: float
    channel: ChannelConfig
    haptic: HapticView | None
    task: Any
    action_mode: str


class Operator(Protocol):
    """An agent at the operator's station (scripted or learned)."""

    def act(self, observation: Observation) -> np.ndarray:
        """The action for ``observation``, in the env's action space."""
        ...
