"""The operator's side of the loop: action space, the channel, and what reaches the replica.

:class:`OperatorLink` turns one operator action per env step into what the replica's
controllers follow, tick by tick, across the channel (:mod:`telecoop_envs.teleop.channel`):

- ``action_mode="via_point"``: 7 numbers per arm (:mod:`telecoop_envs.teleop.via_point_actions`).
  The action crosses the command channel tagged with its step number; the replica decodes
  it into synchronous via-points at the tick it arrives (once per action, however many
  samples of it arrive).
- ``action_mode="via_point_impedance"``: the same, each arm's 7 numbers followed by a
  stiffness and a damping ratio per axis (:mod:`telecoop_envs.teleop.impedance_actions`),
  which reach the arm's controller with the via-points.
- ``action_mode="haptic"``: ``[hand position (3), hand rotation (3), grasp, tool]`` for the
  arm the master drives (:mod:`telecoop_envs.teleop.haptic_coupling`), then the other arm's 7
  via-point numbers. The master, the hand and both channel directions run every tick.
- ``action_mode="shared"``: the master's 8 numbers, then 7 via-point numbers for every
  arm, then a *source* selector for the master's arm (> 0: the master commands it; <= 0:
  its via-points do). The action space stays fixed while the operator switches the arm
  between teleoperation and autonomous via-points inside an episode (the paper's
  "selecting the communication lines", with no change of gains). The selector crosses
  the command channel with the via-points; at the replica, a switch to the via-points
  starts the arm's path at rest where the master left its set-point, and a switch to the
  master anchors the master's newest pose at the path's current set-point, so the
  set-point does not jump either way. (Switched to a master whose grasp is released, the
  replica gets eq. 7's virtual force from the handle's offset, as in haptic mode.)

The operator's observation of the replica crosses the feedback channel: the replica
samples it at the channel's rate and the operator sees the newest sample that has
arrived. The master's own state is local and reaches the operator undelayed. With an
ideal channel (no delay, jitter or loss, full rate) commands apply at the step's start
and nothing is delayed, at no cost.
"""

from __future__ import annotations

import collections
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from controllers.kernel_call import KernelCall
from controllers.params import ImpedanceRange
from controllers.state import TaskReference
from controllers.trajectory import ViaPointTrajectory
from telecoop_envs.core.observations import ObservationField, ObservationLayout
from telecoop_envs.teleop.channel import ChannelConfig, DelayChannel
from telecoop_envs.teleop.haptic_coupling import ENERGY_PORTS, HAPTIC_ARM_ACTION_SIZE, HapticConfig, HapticTeleoperation
from telecoop_envs.teleop.impedance_actions import ImpedanceActionMap
from telecoop_envs.teleop.operator_view import HapticView, OperatorView
from telecoop_envs.teleop.tick_events import feedback_samples_seen, value_change_ticks
from telecoop_envs.teleop.via_point_actions import ViaPointActionConfig, ViaPointActionMap, WorkspaceBounds

ACTION_MODES = ("via_point", "via_point_impedance", "haptic", "shared")
MASTER_ACTION_MODES = ("haptic", "shared")  # with a haptic master, whose work is per tick


class OperatorLink:
    """Operator action -> channel -> replica references and tool commands, and back.

    The link owns what only it knows about: the master's local observation fields, its
    energy ports and its info (the env asks; it never reaches into the master).

    Args:
        action_mode: "via_point", "via_point_impedance", "haptic" or "shared".
        channel: the channel's quality (both directions).
        action_config: via-point scaling and target mode.
        workspaces, nominal_rotations: per arm, for the via-point map and the master mapping.
        trajectory: the via-point path generator of all arms.
        set_tool: callback ``(arm, command)`` applying a tool command on the replica.
        set_impedance: callback ``(arm, stiffness (6,), damping_ratio (6,))`` commanding an
            arm's controller (via_point_impedance mode).
        impedance_range: what the impedance entries map onto (via_point_impedance mode).
        arm_names: the arms, in order.
        haptic_arm: the arm the master drives (haptic mode).
        haptic_config: the master, hand and mapping (haptic mode).
        observation_size: length of the replica-side flat observation that is fed back.
        dt: tick, s.
    """

    def __init__(
        self,
        *,
        action_mode: str,
        channel: ChannelConfig,
        action_config: ViaPointActionConfig,
        workspaces: tuple[WorkspaceBounds, ...],
        nominal_rotations: np.ndarray,
        trajectory: ViaPointTrajectory,
        set_tool: Callable[[int, float], None],
        set_impedance: Callable[[int, np.ndarray, np.ndarray], None],
        impedance_range: ImpedanceRange,
        arm_names: tuple[str, ...],
        haptic_arm: str,
        haptic_config: HapticConfig | None,
        observation_size: int,
        dt: float,
    ) -> None:
        if action_mode not in ACTION_MODES:
            raise ValueError(f"unknown action_mode {action_mode!r}; choose one of {ACTION_MODES}")
        if haptic_arm not in arm_names:
            raise ValueError(f"unknown haptic_arm {haptic_arm!r}; choose one of {arm_names}")
        if channel.passivity != "none" and action_mode not in MASTER_ACTION_MODES:
            raise ValueError(
                f"passivity={channel.passivity!r} acts at the haptic channel's ports; "
                f"action_mode={action_mode!r} has no master (use 'haptic' or 'shared')"
            )
        self.action_mode = action_mode
        self.channel = channel
        self.trajectory = trajectory
        self._set_tool = set_tool
        self._set_impedance = set_impedance
        self.haptic: HapticTeleoperation | None = None
        self.via_point_arms = tuple(range(len(arm_names)))
        if action_mode in MASTER_ACTION_MODES:
            h = arm_names.index(haptic_arm)
            self.haptic = HapticTeleoperation(
                config=haptic_config or HapticConfig(), channel=channel, arm_index=h, workspace=workspaces[h],
                nominal_rotation=nominal_rotations[h], max_tilt=action_config.max_tilt, dt=dt,
            )  # fmt: skip
            if action_mode == "haptic":
                self.via_point_arms = tuple(i for i in range(len(arm_names)) if i != h)
        self.shared = action_mode == "shared"
        arms = list(self.via_point_arms)
        self._via_point_rows = np.array(arms, dtype=np.int64)  # the via-point action's arm per row
        impedance = ImpedanceActionMap(impedance_range) if action_mode == "via_point_impedance" else None  # checked by the env
        self.action_map = ViaPointActionMap(action_config, tuple(workspaces[i] for i in arms), nominal_rotations[arms], impedance)
        n_via = self.action_map.space.shape[0] + (1 if self.shared else 0)  # shared: the source selector last
        n_haptic = HAPTIC_ARM_ACTION_SIZE if self.haptic is not None else 0
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(n_haptic + n_via,), dtype=np.float32)
        self._n_haptic = n_haptic
        ideal = channel.ideal
        self._commands = None if ideal else DelayChannel(channel, 1 + n_via, dt)
        self._feedback = None if ideal else DelayChannel(channel, observation_size, dt)
        self._payload = np.zeros(1 + n_via)
        self._applied_step = 0.0
        self._feedback_plan: collections.deque[tuple[int, bool]] = collections.deque()  # (sample tick, seen)
        self._placeholder_sends: set[int] = set()
        self._placeholder = np.full(observation_size, np.nan)
        self._tool_events: set[int] = set()  # this compiled step's ticks where the master's tool command arrives
        self._tick_arrays: tuple[np.ndarray, np.ndarray] | None = None  # what tick_calls was given: F/T readings, port powers

    # ------------------------------------------------------------------ what the link owns
    def observation_fields(self) -> list[ObservationField]:
        """Local (undelayed) fields the operator sees besides the replica's."""
        return [] if self.haptic is None else self.haptic.observation_fields()

    def local_observation(self) -> dict[str, np.ndarray]:
        return {} if self.haptic is None else self.haptic.observation()

    def energy_ports(self) -> tuple[str, ...]:
        """Names of the energy ports on the operator's side (the master's, in haptic mode)."""
        return () if self.haptic is None else ENERGY_PORTS

    def info(self) -> dict[str, Any]:
        """The operator side's entries of the env's info (``"master"`` in haptic and shared
        mode; ``drives_replica`` says which source commands the master's arm)."""
        return {} if self.haptic is None else {"master": self.haptic.info()}

    @property
    def master_arm(self) -> int | None:
        """The arm the haptic master drives (its index, 0 left, 1 right); None without a master."""
        return None if self.haptic is None else self.haptic.arm_index

    @property
    def master_drives(self) -> bool:
        """Whether the master commands its arm now (always in haptic mode)."""
        return self.haptic is not None and self.haptic.drives_replica

    def operator_view(
        self, observation_layout: ObservationLayout, nominal_rotations: np.ndarray, step_time: float, task: Any
    ) -> OperatorView:
        """What an operator may read about this link and the env besides its observations."""
        haptic = None
        if self.haptic is not None:
            haptic = HapticView(
                arm_index=self.haptic.arm_index,
                position_scale=self.haptic.config.mapping.position_scale,
                device_workspace=self.haptic.config.device.workspace_box,
                hand_reach=self.haptic.hand_reach[:3],
                setpoint_workspace=self.haptic.workspace,
            )
        return OperatorView(
            observation_layout=observation_layout,
            action_map=self.action_map,
            nominal_rotations=nominal_rotations.copy(),
            step_time=step_time,
            channel=self.channel,
            haptic=haptic,
            task=task,
            action_mode=self.action_mode,
        )

    # ------------------------------------------------------------------ episode
    def reset(self, tick: int, position: np.ndarray, rotation: np.ndarray) -> None:
        """Empty the command path; the master rests, its replica holding ``position``,
        ``rotation`` (per arm, world). Then call :meth:`reset_feedback`."""
        self._applied_step = 0.0
        self._payload[:] = 0.0
        self._feedback_plan.clear()
        self._placeholder_sends.clear()
        if self._commands is not None:
            self._commands.reset(self._payload, tick)
        if self.haptic is not None:
            h = self.haptic.arm_index
            self.haptic.reset(tick, position[h], rotation[h])
            if self.shared:  # an episode starts on the via-points; the first action selects
                self.haptic.hand_over()

    def reset_feedback(self, tick: int, replica_observation: np.ndarray) -> None:
        """Empty the feedback path: it carried ``replica_observation`` before now."""
        if self._feedback is not None:
            self._feedback.reset(replica_observation, tick)

    def begin_step(self, action: np.ndarray, step: int, time: float, tick: int, n_ticks: int, np_random: np.random.Generator) -> None:
        """Take the step's (validated) action at ``time`` (s), ``tick``; with an ideal
        channel the via-points apply now."""
        if self.haptic is not None:
            self.haptic.begin_step(action[: self._n_haptic], tick, n_ticks, np_random)
        via = action[self._n_haptic :]
        if self._commands is None:
            self._apply_via_points(via, time)
        else:
            self._payload[0] = float(step)
            self._payload[1:] = via
            self._commands.begin_step(n_ticks, np_random)
        if self._feedback is not None:
            self._feedback.begin_step(n_ticks, np_random)

    # ------------------------------------------------------------------ tick
    @property
    def passes_through(self) -> bool:
        """True when the replica only follows its via-point paths (ideal channel, no master):
        the env may evaluate the paths itself."""
        return self._commands is None and self.haptic is None

    def reference(self, tick: int, time: float, replica_wrench: np.ndarray, powers: np.ndarray) -> TaskReference:
        """Deliver what has arrived by ``tick`` to the replica and return the references its
        controllers follow at ``time`` (call after ``mj_step1``); ``replica_wrench`` (n_arms,
        6) is the F/T reading fed back to a haptic master, and the tick's power (W) at each
        of :meth:`energy_ports` goes into ``powers``."""
        if self._commands is not None:
            self._commands.send_if_due(tick, self._payload)
            self._take_commands(tick, time)
        reference = self.trajectory.evaluate(time)
        if self.haptic is not None:
            self.haptic.tick(tick, replica_wrench, reference, powers)
            self._apply_tool_change()
        return reference

    def _apply_tool_change(self) -> None:
        """A tool command that reached the master's arm this tick takes effect on the replica."""
        assert self.haptic is not None
        if self.haptic.take_tool_change() and self.haptic.drives_replica:
            self._set_tool(self.haptic.arm_index, self.haptic.received_tool)

    @property
    def has_feedback(self) -> bool:
        """Whether the operator's view of the replica crosses a (non-ideal) channel."""
        return self._feedback is not None

    def feedback_due(self, tick: int) -> bool:
        return self._feedback is not None and self._feedback.due(tick)

    def send_feedback(self, tick: int, replica_observation: np.ndarray) -> None:
        """Send the replica's observation now (at a tick :meth:`feedback_due` allows)."""
        if self._feedback is None:
            raise RuntimeError("the channel is ideal: the operator sees the replica directly, nothing is sent")
        self._feedback.send(tick, replica_observation)

    def delivered_observation(self, tick: int, replica_observation: np.ndarray) -> np.ndarray:
        """The replica observation as the operator sees it at ``tick`` (delayed and held)."""
        if self._feedback is None:
            return replica_observation
        delivered = self._feedback.receive(tick)
        if self._placeholder_sends:
            if self._feedback.held_since in self._placeholder_sends:
                raise RuntimeError(f"the feedback sample of tick {self._feedback.held_since} was skipped but reached the operator")
            held = self._feedback.held_since
            self._placeholder_sends = {t for t in self._placeholder_sends if t > held}
        return delivered

    # ------------------------------------------------------------------ compiled ticks
    @property
    def runs_compiled(self) -> bool:
        """Whether the env's ticks may run compiled: the link has work in Python at a few
        planned ticks only (:meth:`plan_compiled_step`) and its per-tick work, if any, is
        compiled (:meth:`tick_calls`: the simulated master's; a person's device or a remote
        master is read in Python every tick)."""
        return self.haptic is None or self.haptic.runs_compiled

    def tick_calls(self, replica_wrench: np.ndarray, powers: np.ndarray) -> list[KernelCall]:
        """The link's compiled work of a tick, after the paths (for the step begun last):
        the haptic coupling's (its set-point into the references), given the arms' F/T
        readings ``replica_wrench`` (n_arms, 6) and the array of its port ``powers`` (W,
        :meth:`energy_ports`); none without a master."""
        if self.haptic is None:
            return []
        self._tick_arrays = (replica_wrench, powers)
        return [self.haptic.tick_call(replica_wrench, self.trajectory.reference, powers)]

    def plan_compiled_step(self, tick: int, n_ticks: int) -> list[int]:
        """Prepare a step whose ticks run compiled (after :meth:`begin_step`): send the
        step's command packets, and plan its feedback samples and the master's tool
        changes. Returns the ticks, ascending, that need :meth:`event_tick`
        (:mod:`telecoop_envs.teleop.tick_events`)."""
        end = tick + n_ticks
        events: set[int] = set()
        self._tool_events = set() if self.haptic is None else set(self.haptic.tool_change_ticks(end))
        events.update(self._tool_events)
        if self._commands is not None:
            self._commands.send_planned(self._commands.planned_sends(tick, end), self._payload)
            arrival, sent, payloads = self._commands.in_flight_before(end)
            events.update(value_change_ticks(arrival, sent, payloads[:, 0], self._commands.held_since, self._applied_step).tolist())
        self._feedback_plan.clear()
        if self._feedback is not None:
            sends = self._feedback.planned_sends(tick, end + 1)  # with the step end's own sample
            seen = feedback_samples_seen(sends, self._feedback.planned_arrivals(sends.shape[0]), end, n_ticks)
            in_step = sends < end
            self._feedback_plan.extend(zip(sends[in_step].tolist(), seen[in_step].tolist(), strict=True))
            events.update(sends[in_step & seen].tolist())
        return sorted(events)

    def event_tick(self, tick: int, time: float, replica_observation: Callable[[], np.ndarray]) -> None:
        """A planned tick's work, after ``mj_step1``: the feedback sample, then the command
        that arrives, then a tool command reaching the master's arm (the tick's coupling
        runs here, the compiled tick then only writes its set-point), as the Python loop
        does them."""
        self._send_planned_feedback(tick + 1, replica_observation, tick)
        if self._commands is not None:
            self._take_commands(tick, time)
        if tick in self._tool_events:
            assert self.haptic is not None and self._tick_arrays is not None
            replica_wrench, powers = self._tick_arrays
            self.haptic.run_tick_early(replica_wrench, self.trajectory.reference, powers)
            self._apply_tool_change()

    def _take_commands(self, tick: int, time: float) -> None:
        """What the command channel holds at ``tick``: a new action becomes via-points at
        ``time`` (s); a repeat of the applied one changes nothing."""
        assert self._commands is not None
        received = self._commands.receive(tick)
        if received[0] != self._applied_step:
            self._applied_step = float(received[0])
            self._apply_via_points(received[1:], time)

    def finish_compiled_step(self, end: int) -> None:
        """After a compiled step's last tick (``end - 1``): the rest of its feedback samples
        (placeholders), and what arrived on the command channel taken in (nothing to do
        over an ideal channel)."""
        self._send_planned_feedback(end, None, None)
        if self._commands is not None and self._commands.receive(end - 1)[0] != self._applied_step:
            raise RuntimeError(f"a command arrived by tick {end - 1} that the step's plan missed")
        if self.haptic is not None and self.haptic.take_tool_change():
            raise RuntimeError(f"a tool command reached the master's arm by tick {end - 1} that the step's plan missed")

    def _send_planned_feedback(self, before: int, replica_observation: Callable[[], np.ndarray] | None, now: int | None) -> None:
        """Send the planned feedback samples of ticks before ``before``: the one of tick
        ``now`` built by ``replica_observation`` if it can be seen, placeholders for the rest."""
        assert self._feedback is not None or not self._feedback_plan
        placeholders: list[int] = []  # sent together, before the next sample that is built
        while self._feedback_plan and self._feedback_plan[0][0] < before:
            sample, seen = self._feedback_plan.popleft()
            assert self._feedback is not None
            if not seen:
                placeholders.append(sample)
                continue
            if sample != now or replica_observation is None:
                raise RuntimeError(f"the feedback sample of tick {sample} can be seen but was not built")
            self._feedback.send_planned(placeholders, self._placeholder)
            self._placeholder_sends.update(placeholders)
            placeholders = []
            self._feedback.send(sample, replica_observation())
        if placeholders:
            assert self._feedback is not None
            self._feedback.send_planned(placeholders, self._placeholder)
            self._placeholder_sends.update(placeholders)

    # ------------------------------------------------------------------ via-points
    def _apply_via_points(self, via: np.ndarray, time: float) -> None:
        t = self.trajectory
        arms = self._via_point_rows  # the arms the via-point action has rows for, as an index array
        if self.shared:
            self._select_source(bool(via[-1] > 0.0), time)
            via = via[:-1]
        position, rotation, tool = self.action_map.decode(via, t.goal_position[arms], t.goal_rotation[arms])
        commanded = list(range(len(arms)))  # the rows of the arms the via-points command now
        if self.shared and self.master_drives:
            assert self.haptic is not None
            row = self.via_point_arms.index(self.haptic.arm_index)
            position[row], rotation[row] = t.goal_position[arms[row]], t.goal_rotation[arms[row]]  # its path is not used; keep it
            commanded = [r for r in commanded if r != row]
        goal_position, goal_rotation = t.goal_position.copy(), t.goal_rotation.copy()
        goal_position[arms] = position
        goal_rotation[arms] = rotation
        t.set_via_points(time, goal_position, goal_rotation)
        for row in commanded:
            self._set_tool(int(arms[row]), float(tool[row]))
        if self.action_map.impedance is not None:
            stiffness, damping_ratio = self.action_map.decode_impedance(via)
            for row in commanded:
                self._set_impedance(int(arms[row]), stiffness[row], damping_ratio[row])

    def _select_source(self, master: bool, time: float) -> None:
        """Shared mode: switch the master's arm to the selected source without a set-point
        jump (see the module docstring)."""
        assert self.haptic is not None
        h, t = self.haptic.arm_index, self.trajectory
        if master and not self.haptic.drives_replica:
            reference = t.evaluate(time)
            self.haptic.take_over(reference.position[h].copy(), reference.rotation[h].copy())
            self._set_tool(h, self.haptic.received_tool)
        elif not master and self.haptic.drives_replica:
            t.hold_arm(time, h, self.haptic.held_position.copy(), self.haptic.held_rotation.copy())
            self.haptic.hand_over()

    def setpoint(self, arm: int) -> tuple[np.ndarray, np.ndarray]:
        """The set-point the replica's controller of ``arm`` is holding or heading to."""
        if self.haptic is not None and arm == self.haptic.arm_index and self.haptic.drives_replica:
            return self.haptic.held_position, self.haptic.held_rotation
        return self.trajectory.goal_position[arm], self.trajectory.goal_rotation[arm]

    def override_reference(self, reference: TaskReference) -> None:
        """Write the haptic arm's current set-point into ``reference`` (pose only)."""
        if self.haptic is not None and self.haptic.drives_replica:
            i = self.haptic.arm_index
            reference.position[i] = self.haptic.held_position
            reference.rotation[i] = self.haptic.held_rotation
