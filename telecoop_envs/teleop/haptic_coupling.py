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

The state lives in packed arrays and each tick runs as compiled kernels
(:mod:`telecoop_envs.teleop.haptic_tick`), the same in the env's Python loop and, with the
simulated master, inside its compiled loop (:meth:`HapticTeleoperation.tick_call`). A
person's device and a remote master are read in Python, between the kernels.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import telecoop_envs.teleop.haptic_tick as ht
from controllers.kernel_call import KernelCall
from controllers.state import TaskReference
from controllers.trajectory import TrajectoryLimits
from telecoop_envs.core.observations import ObservationField
from telecoop_envs.teleop.channel import LOST, ChannelConfig, DelayChannel
from telecoop_envs.teleop.command_bounds import CommandBounds
from telecoop_envs.teleop.haptic_master import HapticDevice, HapticDeviceParams, HumanHandParams, MasterControlParams
from telecoop_envs.teleop.haptic_tick import CMD_TOOL, COMMAND_SIZE, FEEDBACK_SIZE
from telecoop_envs.teleop.person_at_device import MasterSource, PersonAtDevice
from telecoop_envs.teleop.remote_master import RemoteMaster
from telecoop_envs.teleop.tick_events import value_change_ticks
from telecoop_envs.teleop.time_domain_passivity import PortObserver
from telecoop_envs.teleop.via_point_actions import WorkspaceBounds

HAPTIC_ARM_ACTION_SIZE = 8  # hand position (3), hand rotation (3), grasp, tool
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


# The energy ports this coupling owns, in the order of the port powers its tick writes
# (:func:`telecoop_envs.teleop.haptic_tick.port_powers`).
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
        self._reach = np.concatenate(
            [HAND_REACH * config.device.workspace_box, HAND_ROTATION_REACH * np.asarray(config.device.rotation_half_range)]
        )
        # the packed state (haptic_tick's layout)
        self._ints = np.zeros(ht.N_INTS, dtype=np.int64)
        self._floats = np.zeros(ht.N_FLOATS)
        self._vectors = np.zeros((ht.N_VECTORS, 6))
        self._points = np.zeros((ht.N_POINTS, 3))
        self._frames = np.tile(np.eye(3), (ht.N_FRAMES, 1, 1))
        self._feedback = np.zeros(FEEDBACK_SIZE)
        self._command = np.zeros(COMMAND_SIZE)
        i, f, v = self._ints, self._floats, self._vectors
        i[ht.H_ARM], i[ht.H_STEP_TICKS] = arm_index, 1  # a master process ticks before any step
        i[ht.H_MASTER_CONTROL] = i[ht.H_REPLICA_CONTROL] = self.master_port.control
        i[ht.H_MASTER_REFLECT] = i[ht.H_REPLICA_REFLECT] = self.master_port.reflect
        mapping = config.mapping
        f[ht.HF_DT], f[ht.HF_SCALE], f[ht.HF_MAX_TILT] = dt, mapping.position_scale, max_tilt
        f[ht.HF_MAX_SPEED], f[ht.HF_MAX_ANGULAR_SPEED] = mapping.speed_limits.max_speed, mapping.speed_limits.max_angular_speed
        v[ht.V_FLOW_MAP] = [mapping.position_scale] * 3 + [1.0] * 3  # the set-point's twist per master twist
        v[ht.V_VIRTUAL_K] = mapping.virtual_force_stiffness
        self._points[ht.P_LOW], self._points[ht.P_HIGH] = workspace.low, workspace.high
        self._frames[ht.R_NOMINAL] = nominal_rotation
        # views of the state, world frame
        self.held_position = self._points[ht.P_HELD]
        self.held_rotation = self._frames[ht.R_HELD]
        self.received_wrench = v[ht.V_RECEIVED_WRENCH]
        self._last_pose = v[ht.V_LAST_POSE]
        self._tool_seen = -1.0  # the received tool command the link last looked at
        # a remote master's commands: checked on arrival, the last one in range followed
        self._command_bounds = CommandBounds.for_device(config.device)
        self._remote_command: np.ndarray | None = None
        self._remote_session, self._await_release = 0, True
        self.remote_out_of_range: Counter[str] = Counter()

    # ------------------------------------------------------------------ packed scalars
    @property
    def pressed(self) -> bool:
        """The grasp as the replica last received it."""
        return bool(self._ints[ht.H_PRESSED])

    @property
    def received_tool(self) -> float:
        """The tool command as the replica last received it."""
        return float(self._floats[ht.HF_RECEIVED_TOOL])

    @property
    def tool_button(self) -> float:
        """The simulated hand's tool button this step (+1 pressed, -1 not)."""
        return float(self._floats[ht.HF_TOOL_BUTTON])

    @property
    def drives_replica(self) -> bool:
        """Whether the master commands its arm (False while another source does, shared mode)."""
        return bool(self._ints[ht.H_DRIVES])

    @property
    def link_stale(self) -> bool:
        """A remote master's link has gone quiet: the replica holds its set-point."""
        return bool(self._ints[ht.H_STALE])

    @property
    def runs_compiled(self) -> bool:
        """Whether the whole tick is compiled (:meth:`tick_call`): the simulated master, here."""
        return self.config.person is None and self.config.remote is None

    # ------------------------------------------------------------------ episode / step
    def reset(self, tick: int, replica_position: np.ndarray, replica_rotation: np.ndarray) -> None:
        self.master.reset()
        i, f, v = self._ints, self._floats, self._vectors
        i[ht.H_TICK], i[ht.H_SQUEEZE], i[ht.H_PRESSED], i[ht.H_STALE], i[ht.H_RAN_EARLY] = tick, 0, 0, 0, 0
        i[ht.H_DRIVEN_BY], i[ht.H_DRIVES] = tick - 1, 1
        f[ht.HF_TOOL_BUTTON] = f[ht.HF_RECEIVED_TOOL] = self._tool_seen = -1.0
        for row in (ht.V_HAND_FROM, ht.V_HAND_TO, ht.V_TWIST, ht.V_FEEDFORWARD, ht.V_RECEIVED_WRENCH, ht.V_LAST_POSE):
            v[row] = 0.0
        self.held_position[:] = replica_position
        self.held_rotation[:] = replica_rotation
        self.master_port.reset()
        self.replica_port.reset()
        self._fill_command()
        self.command_channel.reset(self._command, tick)
        self.feedback_channel.reset(np.zeros(FEEDBACK_SIZE), tick)

    def take_over(self, position: np.ndarray, rotation: np.ndarray) -> None:
        """The master starts to command the replica arm, which is at the set-point
        ``position``, ``rotation`` (world): the master's newest received pose is anchored
        there, so the set-point moves on from where the other source left it."""
        self.held_position[:] = position
        self.held_rotation[:] = rotation
        self._vectors[ht.V_ANCHOR_MASTER] = self._last_pose
        self._points[ht.P_ANCHOR] = position
        self._frames[ht.R_ANCHOR] = rotation
        self._vectors[[ht.V_TWIST, ht.V_FEEDFORWARD]] = 0.0
        self._ints[ht.H_DRIVES] = 1

    def hand_over(self) -> None:
        """Another source commands the replica arm from now on; the master keeps running
        (the hand, the device and the channel) and its set-point is no longer applied."""
        self._ints[ht.H_DRIVES] = 0
        self._vectors[[ht.V_TWIST, ht.V_FEEDFORWARD]] = 0.0

    def begin_step(self, action: np.ndarray, tick: int, n_ticks: int, np_random: np.random.Generator) -> None:
        """Take the operator's action for this step: ``[hand position (3), hand rotation
        (3), grasp, tool]`` in [-1, 1]; the hand target is reached at the step's end."""
        a = np.clip(action, -1.0, 1.0)
        v = self._vectors
        v[ht.V_HAND_FROM] = v[ht.V_HAND_TO]
        v[ht.V_HAND_TO] = a[:6] * self._reach
        v[ht.V_HAND_RATE] = (v[ht.V_HAND_TO] - v[ht.V_HAND_FROM]) / (n_ticks * self.dt)
        self._ints[ht.H_SQUEEZE] = a[6] > 0.0
        self._floats[ht.HF_TOOL_BUTTON] = a[7]
        self._ints[ht.H_TICK], self._ints[ht.H_STEP_START], self._ints[ht.H_STEP_TICKS] = tick, tick, n_ticks
        self.command_channel.begin_step(n_ticks, np_random)
        self.feedback_channel.begin_step(n_ticks, np_random)

    # ------------------------------------------------------------------ tick
    def tick(self, tick: int, replica_wrench: np.ndarray, reference: TaskReference, powers: np.ndarray) -> None:
        """One tick: feedback channel, master dynamics (its port's passivity controller
        first), command channel, replica reference, and this tick's power (W) at each of
        :data:`ENERGY_PORTS` into ``powers`` (3). ``replica_wrench`` (n_arms, 6) holds the
        arms' F/T readings (N, N m, world). With a remote master the master's half runs in
        its process and the link carries both directions."""
        self._ints[ht.H_TICK] = tick
        if self.runs_compiled:
            ht.coupling_tick(*self._tick_arguments(replica_wrench, reference.packed, powers))
            return
        wrench = replica_wrench[self.arm_index]
        fb = self.feedback_channel.arrays
        ht.feedback_half(self._ints, self._feedback, self.replica_port.side, wrench, *fb.send_arguments, fb.held)
        remote = self.config.remote
        if remote is None:
            self.command_channel.send_if_due(tick, self.master_tick(tick, fb.held))
        else:
            remote.send(fb.held)
            if remote.poll():
                self._take_remote_command(remote.held)
            self._ints[ht.H_STALE] = remote.stale or self._remote_command is None
            if not self.link_stale:
                assert self._remote_command is not None
                self.command_channel.send_if_due(tick, self._remote_command)
        cmd = self.command_channel.arrays
        ht.replica_half(
            self._ints, self._floats, self._vectors, self._points, self._frames, self.replica_port.side, wrench,
            cmd.ints, cmd.slots, cmd.payloads, cmd.held,
        )  # fmt: skip
        ht.write_reference(self._ints, self._vectors, self._points, self._frames, reference.packed)
        m = self.master
        ht.port_powers(m.hand_wrench, m.she_wrench, m.feedback_wrench, m.velocity, powers)
        self._ints[ht.H_TICK] = tick + 1

    def _take_remote_command(self, payload: np.ndarray) -> None:
        """A new command from a remote master: kept if it is in range
        (:class:`~telecoop_envs.teleop.command_bounds.CommandBounds`), else dropped and
        counted by reason (the replica keeps following the last one in range). From a new
        master session its grasp reads as released until the master has released it once."""
        reason = self._command_bounds.violation(payload)
        if reason is not None:
            self.remote_out_of_range[reason] += 1
            return
        session = self.config.remote.session if self.config.remote is not None else 0
        if session != self._remote_session:  # a new master: its clutch counts from a release
            self._remote_session, self._await_release = session, True
        if self._await_release and payload[ht.CMD_PRESSED] == 0.0:
            self._await_release = False
        if self._remote_command is None:
            self._remote_command = payload.copy()
        else:
            self._remote_command[:] = payload
        if self._await_release:
            self._remote_command[ht.CMD_PRESSED] = 0.0

    def master_tick(self, tick: int, feedback: np.ndarray) -> np.ndarray:
        """The master's half of a tick: take the received ``feedback`` payload (the
        replica's wrench and channel energies), advance the master and its port's
        passivity controller, and return the command payload to send. A master process
        (``telecoop.station``) runs this alone."""
        self._ints[ht.H_TICK] = tick
        m = self.master
        if isinstance(m, HapticDevice):
            ht.simulated_master(
                self._ints, self._floats, self._vectors, self.master_port.side, feedback, self._command, *m.tick_arrays
            )  # fmt: skip
            return self._command
        # the ports carry the position channel: while the grasp is released the handle
        # commands a force (eq. 7), which is not theirs
        position_mode = m.grasp_pressed
        v = self._vectors
        ht.master_before(self._ints, self._floats, v, self.master_port.side, feedback, m.velocity, position_mode)
        m.tick(v[ht.V_HAND_POSE], v[ht.V_HAND_RATE], bool(self._ints[ht.H_SQUEEZE]), v[ht.V_RENDERED])
        self._fill_command(position_mode)
        return self._command

    def _fill_command(self, position_mode: bool = False) -> None:
        """The command payload from the master as it is now (its port's account first, in
        ``position_mode``)."""
        m = self.master
        tool = m.tool if isinstance(m, PersonAtDevice) else self.tool_button
        ht.master_after(
            self._ints, self._floats, self._vectors, self.master_port.side, self._command, m.pose, m.velocity,
            m.grasp_pressed, tool, m.feedback_wrench, m.feedback_gain, position_mode,
        )  # fmt: skip

    def _tick_arguments(self, replica_wrench: np.ndarray, reference: np.ndarray, powers: np.ndarray) -> tuple:
        assert isinstance(self.master, HapticDevice)
        fb, cmd = self.feedback_channel.arrays, self.command_channel.arrays
        return (
            self._ints, self._floats, self._vectors, self._points, self._frames, self._feedback, self._command,
            self.master_port.side, self.replica_port.side, *fb.send_arguments, fb.held, *cmd.send_arguments, cmd.held,
            *self.master.tick_arrays, replica_wrench, reference, powers,
        )  # fmt: skip

    # ------------------------------------------------------------------ compiled ticks
    def tick_call(self, replica_wrench: np.ndarray, reference: TaskReference, powers: np.ndarray) -> KernelCall:
        """The compiled loop's call for the step begun last (:meth:`begin_step` may grow the
        channels' rings): :func:`~telecoop_envs.teleop.haptic_tick.coupling_tick` with
        ``replica_wrench`` (n_arms, 6, the F/T readings), ``reference`` and the port
        ``powers`` (3, W)."""
        return KernelCall(ht.coupling_tick, self._tick_arguments(replica_wrench, reference.packed, powers))

    def tool_change_ticks(self, end: int) -> list[int]:
        """The ticks before ``end`` at which the tool command the replica holds changes,
        from the packets in flight and this step's (all carrying the step's tool button),
        for the step begun last; changes nothing."""
        channel = self.command_channel
        if self.tool_button == self.received_tool and channel.all_in_flight_carry(CMD_TOOL, self.received_tool):
            return []  # every packet that can arrive carries the tool command held now
        first = int(self._ints[ht.H_TICK])
        sends = channel.planned_sends(first, end)
        travel = channel.planned_arrivals(sends.shape[0])
        arrives = sends + travel
        planned = (travel != LOST) & (arrives < end)
        arrival, sent, payloads = channel.in_flight_before(end)
        arrival = np.concatenate([arrival, arrives[planned]])
        sent = np.concatenate([sent, sends[planned]])
        tool = np.concatenate([payloads[:, CMD_TOOL], np.full(int(planned.sum()), self.tool_button)])
        order = np.lexsort((sent, arrival))
        return value_change_ticks(arrival[order], sent[order], tool[order], channel.held_since, self.received_tool).tolist()

    def run_tick_early(self, replica_wrench: np.ndarray, reference: TaskReference, powers: np.ndarray) -> None:
        """Run this tick's coupling work now, from Python (a tool command arrives: its effect
        on the task is Python's); the compiled call of the same tick then only writes the
        reference."""
        ht.coupling_tick(*self._tick_arguments(replica_wrench, reference.packed, powers))
        self._ints[ht.H_RAN_EARLY] = 1

    def take_tool_change(self) -> bool:
        """Whether the received tool command changed since the last call."""
        changed = self.received_tool != self._tool_seen
        self._tool_seen = self.received_tool
        return changed

    # ------------------------------------------------------------------ readouts
    @property
    def hand_target(self) -> np.ndarray:
        """(6,) the simulated hand's target at the step's end, from the step's action:
        position (m) and rotation vector (rad), device frame."""
        return self._vectors[ht.V_HAND_TO].copy()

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

    def info(self) -> dict[str, Any]:
        """The master's state for the env's ``info["master"]``."""
        m, last_tick = self.master, int(self._ints[ht.H_TICK]) - 1
        return {
            "pose": (m.pose if self.config.remote is None else self._last_pose).copy(),  # a remote master's: as received
            "motor_wrench": m.motor_wrench.copy(),
            "hand_wrench": m.hand_wrench.copy(),
            "grasp_pressed": m.grasp_pressed if self.config.remote is None else self.pressed,  # a remote master's: as received
            "replica_following": self.pressed and self.drives_replica,
            "drives_replica": self.drives_replica,
            "received_wrench": self.received_wrench.copy(),
            "link_stale": self.link_stale,
            "link_out_of_range": sum(self.remote_out_of_range.values()),  # a remote master's commands dropped on arrival
            # how old, at the last tick, the master state the replica follows and the wrench
            # the master renders are (s): the channel's delay as measured, not as configured
            "command_age_s": (last_tick - self.command_channel.held_since) * self.dt,
            "feedback_age_s": (last_tick - self.feedback_channel.held_since) * self.dt,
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
            ObservationField(
                "master/feedback_wrench", 6, "the fed-back share of F_M: K_A times the replica's wrench as received, N and N m"
            ),
        ]

    def observation(self) -> dict[str, np.ndarray]:
        """The operator's local view of the master (not delayed)."""
        m = self.master
        return {
            "master/pose": m.pose,
            "master/velocity": m.velocity,
            "master/grasp": np.array([m.grasp, 1.0 if m.grasp_pressed else 0.0]),
            "master/motor_wrench": m.motor_wrench,
            "master/feedback_wrench": m.feedback_wrench,
        }
