"""A Haply Inverse3 as a master device, through Haply's hardware API for Python
(``pip install HaplyHardwareAPI``; the calls its 2023 samples use: ``detect_inverse3s``,
``SerialStream``, ``Inverse3``, ``device_wakeup_dict``, ``end_effector_force``).

The Inverse3 is a 3-DoF device: position and force, no wrist and no buttons (Haply's
VerseGrip, which adds them, is not supported here). So the orientation reads zero, the
clutch is held closed (``clutch=True``: the replica follows the handle from the start)
and the tool is off. The position is taken relative to where the handle was at
``connect()`` (its workspace centre is elsewhere in the device's own frame), through
``axes`` (a signed permutation, device frame to the master's; identity by default: check
it against the device's manual before use). ``end_effector_force`` sends a force and
returns the newest position and velocity in one call, so each read sends the force
computed at the previous tick (one 1 ms tick of latency).

Not run against an Inverse3 here (none is attached to the machines this suite is built
on); the calls are tested against a fake of the API.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from telecoop_envs.teleop.person_at_device import MasterReading


class HaplyInverse3Device:
    """A Haply Inverse3 (see the module doc)."""

    renders_force = True

    def __init__(self, clutch: bool = True, axes: np.ndarray | None = None, port: str | None = None) -> None:
        self.clutch = bool(clutch)
        self.axes = np.eye(3) if axes is None else np.asarray(axes, dtype=np.float64)
        if (
            self.axes.shape != (3, 3)
            or not np.allclose(np.abs(self.axes).sum(axis=0), 1.0)
            or not np.allclose(np.abs(self.axes), np.abs(self.axes).round())
        ):
            raise ValueError(f"axes must be a signed 3x3 permutation, got {axes!r}")
        self.port = port
        self._device: Any = None
        self._centre = np.zeros(3)
        self._force = np.zeros(3)
        self._safe = False

    def connect(self) -> None:
        try:
            import HaplyHardwareAPI
        except ImportError as exc:
            raise ImportError("the Haply Inverse3 needs Haply's API: pip install HaplyHardwareAPI") from exc
        ports = [self.port] if self.port is not None else list(HaplyHardwareAPI.detect_inverse3s())
        if not ports:
            raise RuntimeError("no Haply Inverse3 found (is it plugged in and powered?)")
        self._device = HaplyHardwareAPI.Inverse3(HaplyHardwareAPI.SerialStream(ports[0]))
        self._device.device_wakeup_dict()
        position, _ = self._device.end_effector_force([0.0, 0.0, 0.0])
        self._centre = np.asarray(position, dtype=np.float64)
        self._force[:] = 0.0

    def close(self) -> None:
        if self._device is not None:
            self._device.end_effector_force([0.0, 0.0, 0.0])
            self._device = None

    def read(self) -> MasterReading:
        if self._device is None:
            raise RuntimeError("the Haply Inverse3 is not connected: call connect() first")
        # the force goes out in the device's frame: the inverse of the signed permutation is its transpose
        position, velocity = self._device.end_effector_force(list(self.axes.T @ self._force))
        pose = np.concatenate([self.axes @ (np.asarray(position, dtype=np.float64) - self._centre), np.zeros(3)])
        twist = np.concatenate([self.axes @ np.asarray(velocity, dtype=np.float64), np.zeros(3)])
        return MasterReading(pose=pose, velocity=twist, grasp=self.clutch, tool=False)

    def send_feedback(self, wrench: np.ndarray) -> None:
        """Keep the force of ``wrench`` for the next read (the device renders no torque);
        ignored while in the safe state."""
        if not self._safe:
            self._force[:] = np.asarray(wrench, dtype=np.float64)[:3]

    def safe_stop(self) -> None:
        """The device's safe state: zero force on every read until :meth:`resume` (the
        Inverse3 has no brakes; its force is set with each read)."""
        self._safe = True
        self._force[:] = 0.0

    def resume(self) -> None:
        self._safe = False
