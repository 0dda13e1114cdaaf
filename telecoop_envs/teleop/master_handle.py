"""A master handle in the scene that a person drags with the mouse in MuJoCo's viewer.

The handle is a mocap body (a sphere with a short stem along the tool axis), drawn only:
it has no collision (``contype = conaffinity = 0``) and, being mocap, no dynamics, so it
changes no rollout. MuJoCo's viewer moves a selected mocap body where the mouse drags it
(``mjv_applyPerturbPose`` in the viewer's ``sync``): double-click the handle to select it,
then Ctrl + right drag moves it in the plane facing the camera (with Shift, in the
horizontal plane) and Ctrl + left drag turns it.

At each reset the handle is placed on the driven arm's tool-centre point. A source that
reads it (``telecoop.devices.MouseDevice``) reports the handle's displacement from there
divided by the mapping's position scale ``s`` as the device pose, so that, with the clutch
closed, the replica's set-point follows the handle one to one in the world
(``x_d = x_anchor + s (x_M - x_M,anchor)``, eq. 6).

A source that wants the handle meets :class:`HandleDriven`; the env then adds the body to
its scene and hands the source its :class:`MasterHandle`.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import mujoco
import numpy as np

HANDLE_BODY = "master_handle"
HANDLE_RADIUS = 0.02  # m: large enough to pick with the mouse at the overview's distance
HANDLE_STEM = 0.06  # m: the stem's length along the tool axis, so that turns are visible
HANDLE_RGBA = (0.95, 0.75, 0.1, 0.6)  # translucent amber: the arm shows through it


def add_master_handle(spec: mujoco.MjSpec) -> None:
    """Add the handle's mocap body (visual geoms only) to ``spec``'s world."""
    body = spec.worldbody.add_body(name=HANDLE_BODY, mocap=True)
    for geom in (
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[HANDLE_RADIUS, 0.0, 0.0]),
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.004, HANDLE_STEM / 2, 0.0], pos=[0.0, 0.0, HANDLE_STEM / 2]),
    ):
        geom.contype = geom.conaffinity = 0
        geom.rgba = list(HANDLE_RGBA)
        geom.mass = 0.0


class MasterHandle:
    """The handle's pose in ``data`` (world frame) and its home, the pose it was placed at."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, position_scale: float) -> None:
        body = model.body(HANDLE_BODY)
        if model.body_mocapid[body.id] < 0:
            raise ValueError(f"the body {HANDLE_BODY!r} is not a mocap body")
        self._data = data
        self._mocap = int(model.body_mocapid[body.id])
        self.position_scale = float(position_scale)
        self.home_position = np.zeros(3)
        self.home_rotation = np.eye(3)
        self.placements = 0  # how many times the handle was placed (once per reset)
        # read once per 1 ms tick: buffers, no allocation but the pose returned
        self._home_inverse = np.array([1.0, 0.0, 0.0, 0.0])  # the home orientation's conjugate quaternion
        self._turn = np.zeros(4)

    def place(self, position: np.ndarray, rotation: np.ndarray) -> None:
        """Put the handle at ``position`` (m) with ``rotation`` (3x3), both world, and make
        that its home."""
        self.home_position[:] = position
        self.home_rotation[:] = rotation
        mujoco.mju_mat2Quat(self._home_inverse, self.home_rotation.ravel())
        mujoco.mju_negQuat(self._home_inverse, self._home_inverse)
        self.placements += 1
        self.return_home()

    def return_home(self) -> None:
        self._data.mocap_pos[self._mocap] = self.home_position
        mujoco.mju_mat2Quat(self._data.mocap_quat[self._mocap], self.home_rotation.ravel())

    @property
    def position(self) -> np.ndarray:
        """(3,) the handle's position, world, m."""
        return self._data.mocap_pos[self._mocap].copy()

    def device_pose(self) -> np.ndarray:
        """(6,) the pose a device at the master would read: the handle's displacement from
        home divided by the position scale (m), and its rotation from home as a rotation
        vector in the world frame (rad)."""
        pose = np.empty(6)
        np.subtract(self._data.mocap_pos[self._mocap], self.home_position, out=pose[:3])
        pose[:3] /= self.position_scale
        mujoco.mju_mulQuat(self._turn, self._data.mocap_quat[self._mocap], self._home_inverse)  # R R_home^T
        mujoco.mju_quat2Vel(pose[3:], self._turn, 1.0)  # its rotation vector
        return pose


@runtime_checkable
class HandleDriven(Protocol):
    """A master source read off the scene's handle: the env adds the handle and gives it."""

    def attach_handle(self, handle: MasterHandle) -> None:
        """Read the pose from ``handle`` from now on."""
        ...
