"""The keyboard as a master device, for a person at MuJoCo's viewer.

MuJoCo's passive viewer (``mujoco.viewer.launch_passive(..., key_callback=...)``) reports
key presses only, not releases, so a key cannot be held to move: each press of a
direction key changes the virtual handle's velocity by one step along its axis, and the
handle moves at that velocity until the stop key (or a press the other way) ends it. The
clutch and the tool are toggles. Keys (GLFW key codes, as the viewer passes them):

==================  =====================================================
Up / Down           +x / -x (away from / toward the person), one speed step
Left / Right        +y / -y
Page Up / Page Down +z / -z
End                 stop the handle
Enter               clutch (grasp) on / off: on, the replica follows
Insert              tool on / off
Home                stop and return the handle to the device's centre
Q                   end the session (q at the master station's terminal)
==================  =====================================================

The handle has no motors (``renders_force`` is False): the person reads the feedback off
the viewer's force arrows instead.
"""

from __future__ import annotations

import threading

import numpy as np

from telecoop_envs.teleop.person_at_device import MasterReading

KEY_UP, KEY_DOWN, KEY_LEFT, KEY_RIGHT = 265, 264, 263, 262
KEY_PAGE_UP, KEY_PAGE_DOWN, KEY_HOME, KEY_END = 266, 267, 268, 269
KEY_ENTER, KEY_INSERT = 257, 260
# key -> (axis, direction) of one speed step
DIRECTION_KEYS = {
    KEY_UP: (0, 1.0),
    KEY_DOWN: (0, -1.0),
    KEY_LEFT: (1, 1.0),
    KEY_RIGHT: (1, -1.0),
    KEY_PAGE_UP: (2, 1.0),
    KEY_PAGE_DOWN: (2, -1.0),
}
SPEED_STEP = 0.01  # m/s per press: a 9.5 cm half-range crossed in ~10 s at one step
MAX_SPEED = 0.05  # m/s: five presses; the replica's set-point is limited to 0.25 m/s after the x3 scaling
REACH = 0.095  # m: the handle stays within the Sigma.7's +-9.5 cm


class ButtonKeys:
    """The clutch and the tool as toggles on the viewer's key presses: Enter and Insert."""

    def __init__(self) -> None:
        self.grasp = False
        self.tool = False

    def release(self) -> None:
        self.grasp = self.tool = False

    def on_key(self, keycode: int) -> None:
        if keycode == KEY_ENTER:
            self.grasp = not self.grasp
        elif keycode == KEY_INSERT:
            self.tool = not self.tool


class ViewerDevice:
    """What the devices driven from MuJoCo's viewer share (the keyboard, the mouse): a read
    once per simulation tick (``dt``, s), a lock between the viewer's key callback and the
    simulation's reads, the clutch and tool keys (:class:`ButtonKeys`), and no motors."""

    renders_force = False

    def __init__(self, dt: float = 0.001) -> None:
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0 s, got {dt}")
        self.dt = float(dt)
        self._lock = threading.Lock()
        self.buttons = ButtonKeys()

    def send_feedback(self, wrench: np.ndarray) -> None:
        """No motors: nothing to render."""


class KeyboardDevice(ViewerDevice):
    """A virtual handle moved by key presses (see the module doc); :meth:`read` advances
    it by ``dt`` (the simulation tick, s) per read."""

    def __init__(self, dt: float = 0.001) -> None:
        super().__init__(dt)
        self._position = np.zeros(3)
        self._velocity = np.zeros(3)

    def connect(self) -> None:
        self.on_key(KEY_HOME)
        with self._lock:
            self.buttons.release()

    def close(self) -> None:
        self.on_key(KEY_END)

    def on_key(self, keycode: int) -> None:
        """One key press (the viewer's ``key_callback``); other keys are ignored."""
        with self._lock:
            if keycode in DIRECTION_KEYS:
                axis, direction = DIRECTION_KEYS[keycode]
                self._velocity[axis] = float(np.clip(self._velocity[axis] + direction * SPEED_STEP, -MAX_SPEED, MAX_SPEED))
            elif keycode == KEY_END:
                self._velocity[:] = 0.0
            elif keycode == KEY_HOME:
                self._velocity[:] = 0.0
                self._position[:] = 0.0
            else:
                self.buttons.on_key(keycode)

    def read(self) -> MasterReading:
        with self._lock:
            self._position += self.dt * self._velocity
            outside = np.abs(self._position) > REACH
            self._position[:] = np.clip(self._position, -REACH, REACH)
            self._velocity[outside] = 0.0  # at the end of its travel the handle stops
            pose = np.concatenate([self._position, np.zeros(3)])
            velocity = np.concatenate([self._velocity, np.zeros(3)])
            return MasterReading(pose=pose, velocity=velocity, grasp=self.buttons.grasp, tool=self.buttons.tool)
