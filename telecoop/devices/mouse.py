"""The mouse as a master device: a handle in MuJoCo's viewer, dragged to where the tool
should go.

The env adds the handle to its scene (:mod:`telecoop_envs.teleop.master_handle`, a mocap
body drawn as an amber ball with a stem) and places it on the driven arm's tool-centre
point at each reset. In the viewer: double-click the handle to select it, then

==========================  ===========================================================
Ctrl + right drag           move the handle (in the plane facing the camera; with
                            Shift, in the horizontal plane)
Ctrl + left drag            turn it
Enter                       clutch (grasp) on / off: on, the replica follows the handle
Insert                      tool on / off
Home                        put the handle back where it was placed
==========================  ===========================================================

The pose read is the handle's displacement from its home divided by the mapping's
position scale, so with the clutch on the set-point follows the handle one to one in the
world (through the set-point's speed limits). The viewer moves the handle when it redraws,
once per env step (10 ms in a session), so the handle's velocity is the pose's finite
difference, low-passed with a 20 ms time constant: a raw difference would read a 10 ms
move as one tick at ten times the speed. No motors (``renders_force`` is False).
"""

from __future__ import annotations

import numpy as np

from telecoop.devices.keyboard import KEY_HOME, ViewerDevice
from telecoop_envs.teleop.master_handle import MasterHandle
from telecoop_envs.teleop.person_at_device import MasterReading

VELOCITY_TIME_CONSTANT = 0.02  # s: two viewer frames in a session


class MouseDevice(ViewerDevice):
    """The scene's master handle, read once per tick (``dt``, s), with the clutch and the
    tool on keys (see the module doc)."""

    def __init__(self, dt: float = 0.001) -> None:
        super().__init__(dt)
        self._handle: MasterHandle | None = None
        self._pose = np.zeros(6)
        self._velocity = np.zeros(6)
        self._placements = -1

    def attach_handle(self, handle: MasterHandle) -> None:
        self._handle = handle

    def connect(self) -> None:
        with self._lock:
            self.buttons.release()
            self._velocity[:] = 0.0

    def close(self) -> None:
        """Nothing to release."""

    def on_key(self, keycode: int) -> None:
        """One key press (the viewer's ``key_callback``)."""
        with self._lock:
            if keycode == KEY_HOME and self._handle is not None:
                self._handle.return_home()
            else:
                self.buttons.on_key(keycode)

    def read(self) -> MasterReading:
        if self._handle is None:
            raise RuntimeError("the mouse reads the scene's master handle: make the env with HapticConfig(person=this device)")
        with self._lock:
            pose = self._handle.device_pose()
            if self._handle.placements != self._placements:  # placed anew (a reset): no motion between
                self._placements = self._handle.placements
                self._pose[:] = pose
                self._velocity[:] = 0.0
            self._velocity += (self.dt / VELOCITY_TIME_CONSTANT) * ((pose - self._pose) / self.dt - self._velocity)
            self._pose[:] = pose
            return MasterReading(pose=pose, velocity=self._velocity.copy(), grasp=self.buttons.grasp, tool=self.buttons.tool)
