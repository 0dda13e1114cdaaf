"""A 3Dconnexion SpaceMouse as a master device, through pyspacemouse (hidapi).

The SpaceMouse is a 6-DoF rate device: its cap's deflection, normalised to [-1, 1] per
axis, is read as the virtual handle's velocity (full deflection: ``MAX_SPEED`` m/s along
x, y, z and ``MAX_ANGULAR_SPEED`` rad/s about them), integrated at the simulation's tick
into the handle's pose and held within the Sigma.7's reach, as the keyboard device does.
Its two buttons toggle the clutch (left) and the tool (right) on each press. It has no
motors. Deflections below ``DEADZONE`` are read as zero (the cap never rests exactly at
zero).

The axis order and signs follow pyspacemouse's state (``x, y, z, roll, pitch, yaw``),
taken as the device frame; a device mounted otherwise needs its own mapping. Not run
against a SpaceMouse here (none is attached to the machines this suite is built on); the
mapping is tested with a scripted state reader.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from telecoop.devices.keyboard import MAX_SPEED, REACH  # full deflection is the keyboard's top speed; the same reach
from telecoop_envs.teleop.person_at_device import MasterReading

MAX_ANGULAR_SPEED = 0.5  # rad/s at full deflection
DEADZONE = 0.05  # of full deflection
ANGULAR_REACH = 0.6  # rad: within the simulated wrist's range
# (six axes in [-1, 1], buttons) of the device's newest state
StateReader = Callable[[], tuple[Sequence[float], Sequence[int]]]


def _pyspacemouse_reader() -> StateReader:
    try:
        import pyspacemouse
    except ImportError as exc:
        raise ImportError("the SpaceMouse device needs pyspacemouse: pip install pyspacemouse (and the hidapi library)") from exc
    if not pyspacemouse.open():
        raise RuntimeError("no SpaceMouse could be opened (is it plugged in, and may this user read its HID device?)")

    def read() -> tuple[Sequence[float], Sequence[int]]:
        state: Any = pyspacemouse.read()
        return (state.x, state.y, state.z, state.roll, state.pitch, state.yaw), tuple(state.buttons)

    return read


class SpaceMouseDevice:
    """A SpaceMouse as a rate-controlled virtual handle (see the module doc); ``reader``
    replaces pyspacemouse (a test, another 6-DoF rate device)."""

    renders_force = False

    def __init__(self, dt: float = 0.001, reader: StateReader | None = None) -> None:
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0 s, got {dt}")
        self.dt, self._reader = float(dt), reader
        self._pose = np.zeros(6)
        self._buttons: tuple[int, ...] = (0, 0)
        self.grasp = self.tool = False

    def connect(self) -> None:
        if self._reader is None:
            self._reader = _pyspacemouse_reader()
        self._pose[:] = 0.0
        self.grasp = self.tool = False

    def close(self) -> None:
        """Nothing to release: pyspacemouse closes the HID device at exit."""

    def read(self) -> MasterReading:
        if self._reader is None:
            raise RuntimeError("the SpaceMouse is not connected: call connect() first")
        axes, buttons = self._reader()
        deflection = np.clip(np.asarray(axes, dtype=np.float64), -1.0, 1.0)
        deflection[np.abs(deflection) < DEADZONE] = 0.0
        velocity = deflection * np.array([MAX_SPEED] * 3 + [MAX_ANGULAR_SPEED] * 3)
        reach = np.array([REACH] * 3 + [ANGULAR_REACH] * 3)
        self._pose += self.dt * velocity
        at_end = np.abs(self._pose) >= reach
        np.clip(self._pose, -reach, reach, out=self._pose)
        velocity[at_end] = 0.0
        pressed = (*(int(b) for b in buttons), 0, 0)  # a one-button device reads as two
        if pressed[0] and not self._buttons[0]:
            self.grasp = not self.grasp
        if pressed[1] and not self._buttons[1]:
            self.tool = not self.tool
        self._buttons = pressed[:2]
        return MasterReading(pose=self._pose.copy(), velocity=velocity, grasp=self.grasp, tool=self.tool)

    def send_feedback(self, wrench: np.ndarray) -> None:
        """No motors: nothing to render."""
