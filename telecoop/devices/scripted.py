"""A scripted device: a pose trajectory played back tick by tick, recording every wrench it
is sent. It stands in for a force-feedback device wherever none is attached (the tests,
a dry run of a person's session)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from telecoop_envs.teleop.person_at_device import MasterReading

# (tick) -> (pose (6), grasp pressed, tool pressed), tick from 0 at connect
Trajectory = Callable[[int], tuple[np.ndarray, bool, bool]]


def hold_still(tick: int) -> tuple[np.ndarray, bool, bool]:
    """The handle at rest at the device's centre, clutch and tool released."""
    return np.zeros(6), False, False


class ScriptedDevice:
    """Plays ``trajectory`` at ``dt`` per read (velocity by finite difference) and keeps
    every wrench it is sent in :attr:`feedback` (N, N m, device frame), as a motorised
    device would receive them, and each change of its safe state in :attr:`safe_changes`
    (the read count and True at :meth:`safe_stop`, False at :meth:`resume`)."""

    def __init__(self, trajectory: Trajectory = hold_still, dt: float = 0.001, renders_force: bool = True) -> None:
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0 s, got {dt}")
        self.trajectory, self.dt, self.renders_force = trajectory, float(dt), bool(renders_force)
        self.feedback: list[np.ndarray] = []
        self.safe_changes: list[tuple[int, bool]] = []
        self._tick = 0
        self._previous: np.ndarray | None = None
        self.connected = False

    def connect(self) -> None:
        self._tick, self._previous, self.connected = 0, None, True
        self.feedback.clear()
        self.safe_changes.clear()

    def close(self) -> None:
        self.connected = False

    def read(self) -> MasterReading:
        pose, grasp, tool = self.trajectory(self._tick)
        pose = np.asarray(pose, dtype=np.float64)
        velocity = np.zeros(6) if self._previous is None else (pose - self._previous) / self.dt
        self._previous = pose
        self._tick += 1
        return MasterReading(pose=pose, velocity=velocity, grasp=grasp, tool=tool)

    def send_feedback(self, wrench: np.ndarray) -> None:
        self.feedback.append(np.array(wrench, dtype=np.float64))

    def safe_stop(self) -> None:
        self.safe_changes.append((self._tick, True))

    def resume(self) -> None:
        self.safe_changes.append((self._tick, False))
