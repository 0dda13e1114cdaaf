"""What a master's command may hold when it arrives from another process.

A local device's reading is clipped to the simulated device's workspace before it drives
anything (:class:`~telecoop_envs.teleop.person_at_device.PersonAtDevice`); a command from a
master process (:mod:`telecoop_envs.teleop.remote_master`) is checked against the same
limits on arrival, whatever its clutch says, and one that is out of range is dropped and
counted, never applied (the replica keeps following the last command in range). The
payload is the command channel's (:mod:`telecoop_envs.teleop.haptic_tick`): pose (6),
velocity (6), grasp pressed (1), tool (1), then the master side's channel energies.

The limits, each with its reasoning:

- pose: the device's workspace, as the device's own joint limits bound it (the master's
  simulated device is limited to it, so an honest master never leaves it), plus
  ``POSE_TOLERANCE`` for round-off;
- velocity: ``MAX_HAND_SPEED`` m/s and ``MAX_HAND_RATE`` rad/s, above anything a hand moves
  a handle at (fast human reaching peaks near 1-2 m/s, wrist rotations near 10-15 rad/s:
  a factor of about 2.5 over both), so a real movement is never dropped;
- grasp pressed: 0 or 1; tool: within [-1, 1] (-1 released, +1 pressed);
- channel energies (J): not negative, and at most ``MAX_CHANNEL_ENERGY``, 1 MJ: a
  session's transmitted energy is the power the hand puts through the port integrated
  over the session, a few watts over hours (about 1e4 J in a 1 h session at 3 W), so a
  larger value is a forged or corrupt packet (one of 1e300 once set the replica's TDPA
  margin to 2e300).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import telecoop_envs.teleop.haptic_tick as ht
from telecoop_envs.teleop.haptic_master import HapticDeviceParams

POSE_TOLERANCE = 1e-6  # m and rad over the workspace's bounds
MAX_HAND_SPEED = 5.0  # m/s
MAX_HAND_RATE = 40.0  # rad/s
MAX_CHANNEL_ENERGY = 1.0e6  # J
OUT_OF_RANGE_REASONS = ("pose", "velocity", "grasp", "tool", "energy")


@dataclass(frozen=True)
class CommandBounds:
    """The range of a master's command payload for a device (see the module docstring)."""

    pose_high: np.ndarray  # (6,) |pose| per component: m, then rad
    speed: float = MAX_HAND_SPEED
    rate: float = MAX_HAND_RATE
    energy: float = MAX_CHANNEL_ENERGY

    @classmethod
    def for_device(cls, device: HapticDeviceParams) -> CommandBounds:
        r, h = device.workspace_radius, device.workspace_half_height
        return cls(np.array([r, r, h, *device.rotation_half_range]) + POSE_TOLERANCE)

    def violation(self, payload: np.ndarray) -> str | None:
        """Why ``payload`` is out of range (a name of :data:`OUT_OF_RANGE_REASONS`), or None."""
        pose = payload[ht.CMD_POSE : ht.CMD_POSE + 6]
        velocity = payload[ht.CMD_VELOCITY : ht.CMD_VELOCITY + 6]
        energies = payload[ht.CMD_ENERGY : ht.COMMAND_SIZE]
        if not np.all(np.abs(pose) <= self.pose_high):
            return "pose"
        if not (np.linalg.norm(velocity[:3]) <= self.speed and np.linalg.norm(velocity[3:]) <= self.rate):
            return "velocity"
        if payload[ht.CMD_PRESSED] not in (0.0, 1.0):
            return "grasp"
        if not abs(payload[ht.CMD_TOOL]) <= 1.0:
            return "tool"
        if not np.all((energies >= 0.0) & (energies <= self.energy)):
            return "energy"
        return None
