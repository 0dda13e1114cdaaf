"""A person at a real input device in the master's place.

In haptic mode the master is normally simulated: a hand model pulls a simulated Sigma.7
toward the operator's action (:mod:`telecoop_envs.teleop.haptic_master`). With
``HapticConfig(person=source)`` a real device takes the hand's and the handle's place: its
pose is the master's pose (through the same scaling, clutch and workspace mapping to the
replica, :mod:`telecoop_envs.teleop.haptic_coupling`), its buttons are the grasp (clutch)
and the tool, and the master controller's ``F_M = FIC_SHE + K_A F_FB`` (paper eq. 5,
saturated at the device's force and torque limits) goes to the device's motors when it
has them. The env's haptic action is then ignored for that arm: the person drives it.

The contract a device meets is :class:`MasterSource`, read once per 1 ms tick of the
simulation. The devices themselves (keyboard and mouse, SpaceMouse, Force Dimension...)
live with the application (``telecoop.devices``), so the library imports no device SDK.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from controllers.cartesian_fic import CartesianFIC
from telecoop_envs.teleop.haptic_master import (
    DOF_FEEDBACK,
    N_DOF_ROWS,
    N_SCALARS,
    N_STATE_ROWS,
    N_WRENCH_ROWS,
    ROW_POSITION,
    ROW_VELOCITY,
    SC_FORCE_LIMIT,
    SC_TORQUE_LIMIT,
    W_FEEDBACK,
    W_MOTOR,
    W_SHE,
    HapticDeviceParams,
    MasterControlParams,
    motor_wrench,
)


@dataclass(frozen=True)
class MasterReading:
    """One read of a device, in the device frame (aligned with the world: the person faces
    the robots), from the device's centre.

    Attributes:
        pose: (6,) handle position (m) and orientation as a rotation vector (rad).
        velocity: (6,) its linear (m/s) and angular (rad/s) velocity.
        grasp: the clutch (the grasp button or gripper) is pressed: the replica follows
            the handle; released, the handle's offset commands a virtual force (eq. 7).
        tool: the tool button (the Dremel) is pressed.
    """

    pose: np.ndarray
    velocity: np.ndarray
    grasp: bool
    tool: bool

    def __post_init__(self) -> None:
        for name in ("pose", "velocity"):
            value = np.asarray(getattr(self, name), dtype=np.float64)
            if value.shape != (6,) or not np.all(np.isfinite(value)):
                raise ValueError(f"a device reading's {name} must be 6 finite numbers, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)


@runtime_checkable
class MasterSource(Protocol):
    """What the master side reads from a person's device, and what it sends back.

    ``renders_force``: the device has motors, and :meth:`send_feedback` reaches them."""

    renders_force: bool

    def read(self) -> MasterReading:
        """The device's newest state (called once per simulation tick)."""
        ...

    def send_feedback(self, wrench: np.ndarray) -> None:
        """Render ``wrench`` (6: N, N m, device frame) on the handle: ``F_M``."""
        ...


class PersonAtDevice:
    """The master side when a person holds a real device: the same surface as the
    simulated :class:`~telecoop_envs.teleop.haptic_master.HapticDevice` (``pose``,
    ``velocity``, ``grasp_pressed``, the wrench shares, ``tick``), driven by ``source``.

    The pose read is clipped to the simulated device's workspace (``device``), so a
    larger device or a drifting mouse cannot command the replica beyond the range the
    mapping was designed for. ``tool`` is the device's tool button, +1 pressed, -1 not.
    """

    def __init__(self, source: MasterSource, device: HapticDeviceParams, control: MasterControlParams, dt: float) -> None:
        if not isinstance(source, MasterSource):
            raise TypeError(f"a person's device must have renders_force, read() and send_feedback(wrench), got {source!r}")
        self.source, self.device, self.control, self.dt = source, device, control, float(dt)
        self.she = CartesianFIC(control.she_gains)
        self._params = np.zeros((N_DOF_ROWS, 7))
        self._params[DOF_FEEDBACK, :6] = control.feedback_scale
        self._scalars = np.zeros(N_SCALARS)
        self._scalars[SC_FORCE_LIMIT], self._scalars[SC_TORQUE_LIMIT] = device.force_limit, device.torque_limit
        self._state = np.zeros((N_STATE_ROWS, 7))
        self._wrenches = np.zeros((N_WRENCH_ROWS, 6))
        high = np.array([device.workspace_radius, device.workspace_radius, device.workspace_half_height, *device.rotation_half_range])
        self._low, self._high = -high, high
        self.pose = self._state[ROW_POSITION, :6]
        self.velocity = self._state[ROW_VELOCITY, :6]
        self.hand_wrench = np.zeros(6)  # the person's own force is not measured
        self.motor_wrench = self._wrenches[W_MOTOR]
        self.she_wrench = self._wrenches[W_SHE]
        self.feedback_wrench = self._wrenches[W_FEEDBACK]
        self.grasp_pressed = False
        self.tool = -1.0
        self.reset()

    def reset(self) -> None:
        self._state[:] = 0.0
        self._wrenches[:] = 0.0
        self.grasp_pressed = False
        self.tool = -1.0
        self.she.reset()

    @property
    def grasp(self) -> float:
        """Grasp opening, m: closed while the clutch is pressed, else fully open."""
        return 0.0 if self.grasp_pressed else float(self.device.grasp_travel)

    @property
    def feedback_gain(self) -> np.ndarray:
        """(6,) ``K_A``."""
        return self._params[DOF_FEEDBACK, :6]

    def tick(self, hand_pose: np.ndarray, hand_velocity: np.ndarray, squeeze: bool, replica_wrench: np.ndarray) -> None:
        """Read the device, compute ``F_M`` for the received ``replica_wrench`` (6, N and
        N m) and send it to the device's motors. The simulated hand's target
        (``hand_pose``, ``hand_velocity``, ``squeeze``) is ignored: the person is the hand."""
        reading = self.source.read()
        np.clip(reading.pose, self._low, self._high, out=self.pose)
        self.velocity[:] = reading.velocity
        self.grasp_pressed = bool(reading.grasp)
        self.tool = 1.0 if reading.tool else -1.0
        motor_wrench(self._state, replica_wrench, self._params, self._scalars, *self.she.arrays, self._wrenches)
        if self.source.renders_force:
            self.source.send_feedback(self.motor_wrench.copy())
