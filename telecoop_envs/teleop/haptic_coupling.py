"""Haptic teleoperation of one arm: hand -> master -> channel -> replica -> channel -> master.

Each 1 ms tick (inside the env's loop, after MuJoCo's position stage):

1. the replica's measured wrench (F/T sensor) enters the feedback channel;
2. the master receives the (delayed, held) wrench, the hand pulls the handle toward the
   hand's target, and the master integrates one tick under ``F_M = FIC_SHE + K_A F_FB``
   (:mod:`telecoop_envs.teleop.haptic_master`); its pose, velocity, grasp state and the tool
   button enter the command channel;
3. the replica receives the (delayed, held) master state and sets the arm's reference
   (paper eqs. 6 and 7):

   - grasp pressed: the FIC tracks the mapped master pose, ``x_d = x_anchor + s (x_M -
     x_M,anchor)`` (position scale ``s``; orientation by the master's relative rotation),
     ``xdot_d = s xdot_M``. The anchors are taken when the grasp closes (a clutch), so
     pressing never makes the set-point jump;
   - grasp released: ``x_d`` holds where it was and the master displacement from its rest
     pose acts as a virtual force, ``F_ff = K_c x_M``, added before ``J^T``.

   Switching changes the reference continuously in pose; the feed-forward force appears or
   vanishes in one tick, and the Panda's torque-rate clamp (1000 N m/s) bounds the torque
   change it causes.

Passivity observers watch the channel's ports on both sides, and with ``passivity="tdpa"``
(or ``"tdpa_er"``) passivity controllers keep it passive
(:mod:`telecoop_envs.teleop.time_domain_passivity`): each side's incoming energy travels
with its packets.

The hand's target comes from the operator's action once per env step and is interpolated
linearly over the step's ticks (the hand moves, it does not jump).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.so3 import orientation_error, rotvec_to_matrix
from controllers.state import TaskReference
from controllers.trajectory import TrajectoryLimits
from telecoop_envs.core.observations import ObservationField
from telecoop_envs.teleop.channel import ChannelConfig, DelayChannel
from telecoop_envs.teleop.haptic_master import HapticDevice, HapticDeviceParams, HumanHandParams, MasterControlParams
from telecoop_envs.teleop.person_at_device import MasterSource, PersonAtDevice
from telecoop_envs.teleop.remote_master import RemoteMaster
from telecoop_envs.teleop.time_domain_passivity import (
    ENERGY_PAYLOAD,
    PortObserver,
    master_port_account,
    master_port_step,
    replica_port_step,
)
from telecoop_envs.teleop.via_point_actions import WorkspaceBounds, clip_tilt

HAPTIC_ARM_ACTION_SIZE = 8  # hand position (3), hand rotation (3), grasp, tool
# command payload: master pose (6), velocity (6), grasp pressed (1), tool (1), the master
# side's transmitted channel energies (ENERGY_PAYLOAD: incoming and reflected per port);
# feedback payload: the wrench (6), the replica side's transmitted channel energies
COMMAND_SIZE = 14 + ENERGY_PAYLOAD
FEEDBACK_SIZE = 6 + ENERGY_PAYLOAD
# The hand's target may lie this many device half-extents (translation) from centre, pushing
# against the handle's stops or the FIC_SHE's rising stiffness (up to ~30 N of hand force),
# and within the wrist's range in rotation.
HAND_REACH = 2.0
HAND_ROTATION_REACH = 1.0


@dataclass(frozen=True)
class HapticMapping:
    """How the master drives the replica.

    Attributes:
        position_scale: replica displacement per master displacement (s), while pressed;
            3 maps the Sigma.7's +-9.5 cm onto +-28 cm of the replica's workspace.
        virtual_force_stiffness: ``K_c`` per axis, N/m and N m/rad: the force (torque) the
            master's displacement from rest commands while the grasp is released.
        speed_limits: the replica's set-point follows the master at most this fast (the
            via-point paths' limits, 0.25 m/s and 1 rad/s): a flick of the handle cannot
            whip the arm (the FIC bounds force, not speed, and the wrist is light).
    """

    position_scale: float = 3.0
    virtual_force_stiffness: tuple[float, ...] = (100.0, 100.0, 100.0, 2.0, 2.0, 2.0)
    speed_limits: TrajectoryLimits = field(default_factory=TrajectoryLimits)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.position_scale) and self.position_scale > 0.0):
            raise ValueError(f"HapticMapping.position_scale must be > 0, got {self.position_scale}")
        k = np.asarray(self.virtual_force_stiffness, dtype=np.float64)
        if k.shape != (6,) or not np.all(np.isfinite(k)) or np.any(k < 0.0):
            raise ValueError(f"HapticMapping.virtual_force_stiffness needs six finite values >= 0, got {self.virtual_force_stiffness}")


@dataclass(frozen=True)
class HapticConfig:
    """The haptic mode's setup: the device, the operator's hand, the master controller and
    the master-to-replica mapping (which arm the master drives is the env's ``haptic_arm``).

    ``person``: a real device held by a person (:class:`~telecoop_envs.teleop.person_at_device.MasterSource`)
    in the simulated hand's and handle's place; None (the default) simulates both. With a
    person, ``device`` still sets the workspace the reading is clipped to and the motor
    limits ``F_M`` is saturated at, and the env's haptic action is ignored.

    ``remote``: the master runs in another process (:mod:`telecoop_envs.teleop.remote_master`)
    and this link carries both directions; the env's haptic action is then ignored too."""

    device: HapticDeviceParams = field(default_factory=HapticDeviceParams)
    hand: HumanHandParams = field(default_factory=HumanHandParams)
    control: MasterControlParams = field(default_factory=MasterControlParams)
    mapping: HapticMapping = field(default_factory=HapticMapping)
    person: MasterSource | None = None
    remote: RemoteMaster | None = None


# The energy ports this coupling owns, in the order of :meth:`HapticTeleoperation.write_port_powers`.
ENERGY_PORTS = ("hand", "master_she", "channel_master")


class HapticTeleoperation:
    """Master, hand, both channel directions and the replica coupling for one arm.

    Args:
        config: device, hand, master controller and mapping.
        channel: the channel's quality (both directions).
        arm_index: the replica arm the master drives.
        workspace: that arm's set-point box, world frame.
        nominal_rotation: that arm's nominal tool orientation (world).
        max_tilt: largest orientation offset of the set-point from it, rad (the via-point
            actions' range).
        dt: tick, s.
    """

    def __init__(
        self,
        *,
        config: HapticConfig,
        channel: ChannelConfig,
        arm_index: int,
        workspace: WorkspaceBounds,
        nominal_rotation: np.ndarray,
        max_tilt: float,
        dt: float,
    ) -> None:
        self.config = config
        self.arm_index = arm_index
        self.workspace = workspace
        self.nominal_rotation = np.asarray(nominal_rotation, dtype=np.float64).copy()
        self.max_tilt = float(max_tilt)
        self.dt = dt
        self.master: HapticDevice | PersonAtDevice = (
            HapticDevice(config.device, config.hand, config.control, dt)
            if config.person is None
            else PersonAtDevice(config.person, config.device, config.control, dt)
        )
        self.command_channel = DelayChannel(channel, COMMAND_SIZE, dt)
        self.feedback_channel = DelayChannel(channel, FEEDBACK_SIZE, dt)
        self.master_port = PortObserver.for_mode(channel.passivity)
        self.replica_port = PortObserver.for_mode(channel.passivity)
        self._feedback = np.zeros(FEEDBACK_SIZE)
        self._rendered = np.zeros(6)
        self._twist_at_tick = np.zeros(6)
        self._step = np.zeros(6)
        self._scale = config.mapping.position_scale
        self._flow_map = np.array([self._scale] * 3 + [1.0] * 3)  # the set-point's twist per master twist
        self._virtual_k = np.asarray(config.mapping.virtual_force_stiffness, dtype=np.float64)
        self._reach = np.concatenate(
            [HAND_REACH * config.device.workspace_box, HAND_ROTATION_REACH * np.asarray(config.device.rotation_half_range)]
        )
        self._limits = config.mapping.speed_limits
        self._hand_from = np.zeros(6)
        self._hand_to = np.zeros(6)
        self._squeeze = False
        self.tool_button = -1.0
        self._step_start = 0
        self._step_ticks = 1
        self._command = np.zeros(COMMAND_SIZE)
        # replica side
        self.pressed = False
        self.received_tool = -1.0
        self.held_position = np.zeros(3)
        self.held_rotation = np.eye(3)
        self._anchor_master = np.zeros(6)
        self._anchor_position = np.zeros(3)
        self._anchor_rotation = np.eye(3)
        self.received_wrench = np.zeros(6)
        self._twist = np.zeros(6)
        self._feedforward = np.zeros(6)
        self._driven_by = -(10**9)
        self._hand_pose = np.zeros(6)
        self._hand_rate = np.zeros(6)
        self.drives_replica = True  # False while another source commands the arm (shared mode)
        self._last_pose = np.zeros(6)  # the newest master pose received at the replica
        self._tick = 0  # the last tick run
        self.link_stale = False  # a remote master's link has gone quiet

    # ------------------------------------------------------------------ episode / step
    def reset(self, tick: int, replica_position: np.ndarray, replica_rotation: np.ndarray) -> None:
        self._tick = tick
        self.link_stale = False
        self.master.reset()
        self._hand_from[:] = 0.0
        self._hand_to[:] = 0.0
        self._squeeze = False
        self.tool_button = -1.0
        self.pressed = False
        self.received_tool = -1.0
        self.held_position[:] = replica_position
        self.held_rotation[:] = replica_rotation
        self._twist[:] = 0.0
        self._feedforward[:] = 0.0
        self._driven_by = tick - 1
        self.master_port.reset()
        self.replica_port.reset()
        self._fill_command()
        self.command_channel.reset(self._command, tick)
        self.feedback_channel.reset(np.zeros(FEEDBACK_SIZE), tick)
        self.received_wrench[:] = 0.0
        self.drives_replica = True
        self._last_pose[:] = 0.0

    def take_over(self, position: np.ndarray, rotation: np.ndarray) -> None:
        """The master starts to command the replica arm, which is at the set-point
        ``position``, ``rotation`` (world): the master's newest received pose is anchored
        there, so the set-point moves on from where the other source left it."""
        self.held_position[:] = position
        self.held_rotation[:] = rotation
        self._anchor_master[:] = self._last_pose
        self._anchor_position[:] = position
        self._anchor_rotation[:] = rotation
        self._twist[:] = 0.0
        self._feedforward[:] = 0.0
        self.drives_replica = True

    def hand_over(self) -> None:
        """Another source commands the replica arm from now on; the master keeps running
        (the hand, the device and the channel) and its set-point is no longer applied."""
        self.drives_replica = False
        self._twist[:] = 0.0
        self._feedforward[:] = 0.0

    def begin_step(self, action: np.ndarray, tick: int, n_ticks: int, np_random: np.random.Generator) -> None:
        """Take the operator's action for this step: ``[hand position (3), hand rotation
        (3), grasp, tool]`` in [-1, 1]; the hand target is reached at the step's end."""
        a = np.clip(action, -1.0, 1.0)
        self._hand_from[:] = self._hand_to
        self._hand_to[:] = a[:6] * self._reach
        self._squeeze = bool(a[6] > 0.0)
        self.tool_button = float(a[7])
        self._step_start = tick
        self._step_ticks = n_ticks
        self._hand_rate[:] = (self._hand_to - self._hand_from) / (n_ticks * self.dt)
        self.command_channel.begin_step(n_ticks, np_random)
        self.feedback_channel.begin_step(n_ticks, np_random)

    # ------------------------------------------------------------------ tick
    def tick(self, tick: int, replica_wrench: np.ndarray, reference: TaskReference) -> None:
        """One tick: feedback channel, master dynamics (its port's passivity controller
        first), command channel, replica reference. With a remote master the master's
        half runs in its process and the link carries both directions."""
        self._tick = tick
        self._feedback[:6] = replica_wrench
        self.replica_port.transmit(self._feedback[6:])
        self.feedback_channel.send_if_due(tick, self._feedback)
        received = self.feedback_channel.receive(tick)
        remote = self.config.remote
        if remote is None:
            self.command_channel.send_if_due(tick, self.master_tick(tick, received))
        else:
            remote.send(received)
            remote.poll()
            self.link_stale = remote.stale
            if not self.link_stale:
                self.command_channel.send_if_due(tick, remote.held)
        self._replica_tick(tick, replica_wrench, reference)

    def master_tick(self, tick: int, feedback: np.ndarray) -> np.ndarray:
        """The master's half of a tick: take the received ``feedback`` payload (the
        replica's wrench and channel energies), advance the master and its port's
        passivity controller, and return the command payload to send. A master process
        (``telecoop.station``) runs this alone."""
        self.received_wrench = feedback[:6]
        self.master_port.receive(feedback[6:])
        alpha = min(1.0, (tick - self._step_start + 1) / self._step_ticks)
        np.multiply(alpha, self._hand_to - self._hand_from, out=self._hand_pose)
        self._hand_pose += self._hand_from
        m = self.master
        # the ports carry the position channel: while the grasp is released the handle
        # commands a force (eq. 7), which is not theirs
        position_mode = m.grasp_pressed
        self._twist_at_tick[:] = m.velocity
        self._rendered[:] = self.received_wrench
        if position_mode:
            master_port_step(self.master_port.side, self._rendered, self._flow_map, self._twist_at_tick, self.dt, self.master_port.control)
        m.tick(self._hand_pose, self._hand_rate, self._squeeze, self._rendered)
        if position_mode:
            master_port_account(self.master_port.side, m.feedback_wrench, m.feedback_gain, self._flow_map, self._twist_at_tick, self.dt)
        self._fill_command()
        return self._command

    def _replica_tick(self, tick: int, replica_wrench: np.ndarray, reference: TaskReference) -> None:
        """The replica's half: the newest command the channel delivers sets the reference."""
        command = self.command_channel.receive(tick)
        self.replica_port.receive(command[14:])
        if self.command_channel.held_since != self._driven_by:  # a newer master state arrived
            elapsed = (self.command_channel.held_since - self._driven_by) * self.dt
            self._driven_by = self.command_channel.held_since
            self._update_setpoint(command, elapsed, replica_wrench)
        if self.link_stale:  # the master is gone: hold the set-point, push nothing
            self._twist[:] = 0.0
            self._feedforward[:] = 0.0
        if self.drives_replica:
            i = self.arm_index
            reference.position[i] = self.held_position
            reference.rotation[i] = self.held_rotation
            reference.twist[i] = self._twist
            reference.wrench[i] = self._feedforward

    def _fill_command(self) -> None:
        m = self.master
        self._command[0:6] = m.pose
        self._command[6:12] = m.velocity
        self._command[12] = 1.0 if m.grasp_pressed else 0.0
        self._command[13] = m.tool if isinstance(m, PersonAtDevice) else self.tool_button
        self.master_port.transmit(self._command[14:])

    def _update_setpoint(self, command: np.ndarray, elapsed: float, replica_wrench: np.ndarray) -> None:
        """The replica's set-point from a received master state (paper eqs. 6 and 7);
        ``elapsed`` (s) since the previous one bounds the set-point's move, and its port's
        passivity controller may make it yield along the measured ``replica_wrench``."""
        pose, velocity = command[0:6], command[6:12]
        pressed = command[12] > 0.5
        self.received_tool = float(command[13])
        self._last_pose[:] = pose
        if not self.drives_replica:
            self.pressed = pressed
            return
        if pressed and not self.pressed:  # clutch in: anchor master and replica here
            self._anchor_master[:] = pose
            self._anchor_position[:] = self.held_position
            self._anchor_rotation[:] = self.held_rotation
        self.pressed = pressed
        if pressed:
            start_position, start_rotation = self.held_position.copy(), self.held_rotation.copy()
            # stay in the arm's workspace box, widened to the anchor (an arm that starts
            # outside the box is not yanked into it; it only cannot move further out)
            candidate = self._anchor_position + self._scale * (pose[:3] - self._anchor_master[:3])
            low = np.minimum(self.workspace.low, self._anchor_position)
            high = np.maximum(self.workspace.high, self._anchor_position)
            move = np.clip(candidate, low, high) - self.held_position
            reach = self._limits.max_speed * elapsed
            distance = float(np.linalg.norm(move))
            self.held_position += move if distance <= reach else move * (reach / distance)
            relative = rotvec_to_matrix(pose[3:]) @ rotvec_to_matrix(self._anchor_master[3:]).T
            turn = orientation_error(relative @ self._anchor_rotation, self.held_rotation)
            reach = self._limits.max_angular_speed * elapsed
            angle = float(np.linalg.norm(turn))
            if angle > reach:
                turn *= reach / angle
            # within the via-points' tilt range of the nominal orientation, widened to the
            # anchor's (as the workspace box): clutching lets the master ratchet the
            # replica's orientation without bound, into the wrist's limits
            bound = max(self.max_tilt, float(np.linalg.norm(orientation_error(self._anchor_rotation, self.nominal_rotation))))
            self.held_rotation[:] = clip_tilt(rotvec_to_matrix(turn) @ self.held_rotation, self.nominal_rotation, bound)
            self._step[:3] = self.held_position - start_position
            self._step[3:] = orientation_error(self.held_rotation, start_rotation)
            if replica_port_step(self.replica_port.side, replica_wrench, self._step, self.replica_port.control):
                self.held_position[:] = start_position + self._step[:3]
                self.held_rotation[:] = rotvec_to_matrix(self._step[3:]) @ start_rotation
            self._twist[:3] = self._scale * velocity[:3]
            self._twist[3:] = velocity[3:]
            self._feedforward[:] = 0.0
        else:
            self._twist[:] = 0.0
            np.multiply(self._virtual_k, pose, out=self._feedforward)

    # ------------------------------------------------------------------ readouts
    @property
    def hand_reach(self) -> np.ndarray:
        """Hand target per action unit (6): m in translation, rad in rotation (device frame)."""
        return self._reach.copy()

    def equivalent_action(self) -> np.ndarray:
        """(8,) the haptic action (this arm's block, in [-1, 1]) whose simulated hand would
        hold the master where it is now: the hand's target is the master's pose plus the
        stretch of the hand's spring that balances the master's motors, ``x_M - F_M / K_h``
        (static balance, per axis), over the hand's reach; the grasp and the tool as pressed.
        A person's or a remote master's session is recorded with it, so that the recording
        replays in the env with the simulated hand."""
        m, hand = self.master, self.config.hand
        stiffness = np.array([hand.stiffness] * 3 + [hand.rotational_stiffness] * 3)
        local = self.config.remote is None  # else the master is known as received
        pose = m.pose if local else self._last_pose
        pressed = m.grasp_pressed if local else self.pressed
        tool = (m.tool if isinstance(m, PersonAtDevice) else self.tool_button) if local else self.received_tool
        action = np.empty(HAPTIC_ARM_ACTION_SIZE)
        np.clip((pose - m.motor_wrench / stiffness) / self._reach, -1.0, 1.0, out=action[:6])
        action[6] = 1.0 if pressed else -1.0
        action[7] = 1.0 if tool > 0.0 else -1.0
        return action

    def write_port_powers(self, out: np.ndarray) -> None:
        """This tick's power (W) into the elements of :data:`ENERGY_PORTS`, written to ``out``
        (3): the hand, FIC_SHE, and the channel at the master's port (it renders the
        fed-back wrench ``K_A F_FB`` on the handle); each ``-(its wrench on the handle) .
        v_master``."""
        master = self.master
        out[0] = -(master.hand_wrench @ master.velocity)
        out[1] = -(master.she_wrench @ master.velocity)
        out[2] = -(master.feedback_wrench @ master.velocity)

    def info(self) -> dict[str, Any]:
        """The master's state for the env's ``info["master"]``."""
        m = self.master
        return {
            "pose": (m.pose if self.config.remote is None else self._last_pose).copy(),  # a remote master's: as received
            "motor_wrench": m.motor_wrench.copy(),
            "hand_wrench": m.hand_wrench.copy(),
            "grasp_pressed": m.grasp_pressed if self.config.remote is None else self.pressed,  # a remote master's: as received
            "replica_following": self.pressed and self.drives_replica,
            "drives_replica": self.drives_replica,
            "received_wrench": self.received_wrench.copy(),
            "link_stale": self.link_stale,
            # how old, at the last tick, the master state the replica follows and the wrench
            # the master renders are (s): the channel's delay as measured, not as configured
            "command_age_s": (self._tick - self.command_channel.held_since) * self.dt,
            "feedback_age_s": (self._tick - self.feedback_channel.held_since) * self.dt,
            "channel_ports": {"master": self.master_port.report(), "replica": self.replica_port.report()},
            "equivalent_action": self.equivalent_action(),
        }

    def observation_fields(self) -> list[ObservationField]:
        """The master's local (undelayed) fields in the operator's observation."""
        return [
            ObservationField("master/pose", 6, "master handle position (m) and wrist rotation vector (rad), device frame"),
            ObservationField("master/velocity", 6, "master handle velocity, m/s and rad/s"),
            ObservationField("master/grasp", 2, "grasp opening (m) and pressed (1) or released (0)"),
            ObservationField("master/motor_wrench", 6, "wrench the master's motors apply to the hand (F_M), N and N m"),
        ]

    def observation(self) -> dict[str, np.ndarray]:
        """The operator's local view of the master (not delayed)."""
        m = self.master
        return {
            "master/pose": m.pose,
            "master/velocity": m.velocity,
            "master/grasp": np.array([m.grasp, 1.0 if m.grasp_pressed else 0.0]),
            "master/motor_wrench": m.motor_wrench,
        }
