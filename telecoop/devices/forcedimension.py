"""A Force Dimension device (Sigma.7, Omega.x, Lambda.7) through the vendor's Python
bindings, ``forcedimension-core`` (``pip install forcedimension-core``; it loads the
Force Dimension SDK's ``libdhd``, which comes with the device).

Written against forcedimension-core 1.0's documented API (SDK 3.16: ``dhd.open``,
``getPositionAndOrientationRad``, ``getLinearVelocity``, ``getAngularVelocityRad``,
``getButton``, ``setForceAndTorqueAndGripperForce``, ``stop``, ``enableForce``, ``close``). It has not run against a
device here (none is attached to the machines this suite is built on); the protocol it
implements is tested with :class:`telecoop.devices.scripted.ScriptedDevice`.

The device's frame is taken as the master's (the person faces the robots with the
device's x axis pointing at them); the wrist joint angles are used as the rotation vector,
as the simulated Sigma.7 does (exact for small angles). Button 0 is the clutch, button 1
the tool (configurable).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from telecoop_envs.teleop.person_at_device import MasterReading


class ForceDimensionDevice:
    """A Force Dimension haptic device as a master (see the module doc)."""

    renders_force = True

    def __init__(self, clutch_button: int = 0, tool_button: int = 1, device_id: int = -1) -> None:
        self.clutch_button, self.tool_button, self.device_id = int(clutch_button), int(tool_button), int(device_id)
        self._dhd: Any = None
        self._position, self._orientation = [0.0] * 3, [0.0] * 3
        self._linear, self._angular = [0.0] * 3, [0.0] * 3

    def connect(self) -> None:
        try:
            from forcedimension_core import dhd
        except ImportError as exc:
            raise ImportError(
                "the Force Dimension device needs its bindings: pip install forcedimension-core (and the vendor SDK)"
            ) from exc
        if dhd.open() < 0:
            raise RuntimeError(f"no Force Dimension device could be opened: {dhd.errorGetLastStr()} (is it plugged in and powered?)")
        self._dhd = dhd

    def close(self) -> None:
        if self._dhd is not None:
            self._dhd.setForceAndTorqueAndGripperForce([0.0] * 3, [0.0] * 3, 0.0, self.device_id)
            self._dhd.close(self.device_id)
            self._dhd = None

    def safe_stop(self) -> None:
        """The device's own safe state: forces off and the electromagnetic brakes on
        (``dhd.stop``: "disables the force on the haptic device and puts it into BRAKE
        mode", forcedimension-core's docs of SDK 3.16)."""
        if self._dhd is not None:
            self._checked(self._dhd.stop(self.device_id), "stopping the device (brake mode)")

    def resume(self) -> None:
        """Forces on again after :meth:`safe_stop` (``dhd.enableForce``)."""
        if self._dhd is not None:
            self._checked(self._dhd.enableForce(True, self.device_id), "enabling the force")

    def _checked(self, result: int, what: str) -> None:
        if result < 0:
            raise RuntimeError(f"Force Dimension {what} failed: {self._dhd.errorGetLastStr()}")

    def read(self) -> MasterReading:
        if self._dhd is None:
            raise RuntimeError("the Force Dimension device is not connected: call connect() first")
        dhd, device = self._dhd, self.device_id
        self._checked(dhd.getPositionAndOrientationRad(self._position, self._orientation, device), "reading the pose")
        self._checked(dhd.getLinearVelocity(self._linear, device), "reading the velocity")
        self._checked(dhd.getAngularVelocityRad(self._angular, device), "reading the angular velocity")
        return MasterReading(
            pose=np.array([*self._position, *self._orientation]),
            velocity=np.array([*self._linear, *self._angular]),
            grasp=dhd.getButton(self.clutch_button, device) == 1,
            tool=dhd.getButton(self.tool_button, device) == 1,
        )

    def send_feedback(self, wrench: np.ndarray) -> None:
        if self._dhd is None:
            raise RuntimeError("the Force Dimension device is not connected: call connect() first")
        w = np.asarray(wrench, dtype=float)
        self._checked(self._dhd.setForceAndTorqueAndGripperForce(list(w[:3]), list(w[3:]), 0.0, self.device_id), "setting the force")
