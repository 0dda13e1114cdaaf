"""A person drilling, with a hand-held Dremel, a workpiece that the robots hold.

The Dremel is a free body in the scene; the person's hand holds it at its grip with the
impedance of :class:`~telecoop_envs.physics.coworkers.hand.HandImpedance` and carries its
weight. The bit-workpiece forces are the drilling model's (the hole table and the
materials of :mod:`telecoop_envs.physics.materials`), run as a separate tick model. What
the person does, once the task says the workpiece is presented (:meth:`engage`):

1. *approach*: the tip moves to ``standoff`` above the aim point along the drilling axis
   (a minimum-jerk reach of ``approach_time``), spindle on;
2. *push*: along the axis the hand pushes with a thrust that rises, holds and falls over
   seconds (raised-cosine ramps; peak, ramp and hold times drawn per episode from
   ``np_random``, in :class:`HandDrillParams`' ranges), while laterally and in
   orientation it holds the drill on the aim line; physiological tremor (8-12 Hz,
   ~0.15 mm, Elble 1990) moves the hand's target, its amplitude drawn per step. The
   person watches the mark and follows it as the brick moves, with a visuomotor delay
   drawn per episode (0.12-0.20 s: on-line corrections of a hand movement start about
   0.15 s after a visual change, Saunders and Knill 2003; manual tracking loops run with
   delays of that order, Miall, Weir, Wolpert and Stein 1993): the aim point the hand
   holds is where the mark was that long ago;
3. *slip*: once per episode, at a time drawn inside the push, the person loses contact:
   the thrust drops to zero at once and the hand snaps back ``withdraw_distance`` along
   the axis in ``withdraw_time`` (a startle withdrawal), then pauses and pushes again;
4. *return*: when the task calls :meth:`finish` (the hole is deep enough), the spindle
   stops and the hand draws the bit straight out along the axis, then goes back to its
   rest pose.

The tick also measures what the robots achieve: the displacement of the workpiece at the
aim point while pushed, and after the slip the workpiece's peak speed and how far it
rises against the former thrust (its overshoot).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from controllers.compiled import kernel
from controllers.kernel_call import KernelCall
from telecoop_envs.physics.coworkers.hand import HandImpedance, hand_wrench_into, minimum_jerk_into, push_profile
from telecoop_envs.physics.rigid_body import add_force_at_point, dot, point_velocity_into, rotate_back_into, rotate_into

PHASES = ("rest", "approach", "push", "withdraw", "return")
REST, APPROACH, PUSH, WITHDRAW, RETURN = range(5)
TREMOR_BAND = (8.0, 12.0)  # Hz, physiological tremor (Elble 1990)

# Parameters (packed, P_*), SI.
(
    P_STANDOFF, P_APPROACH_TIME, P_WITHDRAW_DISTANCE, P_WITHDRAW_TIME, P_PAUSE_TIME, P_TREMOR_AMPLITUDE,
    P_TOOL_WEIGHT_X, P_TOOL_WEIGHT_Y, P_TOOL_WEIGHT_Z, P_GRIP_TO_TIP, P_DT, P_OVERSHOOT_WINDOW, N_PARAMS,
) = range(13)  # fmt: skip
# Per-episode plan drawn at reset (PL_*): thrust profile (N, s), slip time into the first
# push (s), tremor frequency (Hz) and phase (rad) per axis.
PL_PEAK, PL_RISE, PL_HOLD, PL_FALL, PL_SLIP_AT, PL_FREQUENCY, PL_PHASE, N_PLAN = 0, 1, 2, 3, 4, 5, 8, 11
# State (S_*): phase, time in phase (s), time (s), slipped (0/1), the segment's start and
# the aim point and axis (world), the hand's target rotation (row-major 3x3), the rest
# point, the aim point in the workpiece frame, the workpiece's aim point at push start,
# the tremor scale of this step, the force the hand applied at the grip in the last tick
# (world, N, the tool's weight carried included; for the viewer, not the physics).
(S_PHASE, S_PHASE_TIME, S_TIME, S_SLIPPED, S_START, S_AIM, S_AXIS, S_ROTATION, S_REST, S_AIM_LOCAL, S_PUSH_ORIGIN,
 S_TREMOR_SCALE, S_HAND_FORCE, N_STATE) = (0, 1, 2, 3, 4, 7, 10, 13, 22, 25, 28, 31, 32, 35)  # fmt: skip
# Statistics (ST_*): hand thrust sum (N) and ticks pushing, peak thrust (N), hand work on
# the tool (J), largest workpiece displacement at the aim point while pushed (m), time of
# the slip (s, -1 none), peak workpiece speed and largest rise along -axis after it (m/s, m).
(ST_THRUST_SUM, ST_PUSH_TICKS, ST_THRUST_PEAK, ST_WORK, ST_PUSH_DISPLACEMENT, ST_SLIP_TIME, ST_SLIP_PEAK_SPEED,
 ST_SLIP_RISE, N_STATS) = range(9)  # fmt: skip
# Ids (ID_*): the Dremel body, its grip site, its tip site, the workpiece body.
ID_TOOL, ID_GRIP, ID_TIP, ID_WORKPIECE, N_IDS = range(5)
# Scratch rows of the tick (W_*, three entries each, world frame): the hand's tip target
# and the push's start (m), the axis the hand leaves free, a segment's goal (m), the aim
# point's offset from the workpiece (m), the grip's target (m) and velocity (m/s), the
# hand's force (N), torque (N m) and rotation error (rad), the workpiece's aim point now
# and how far it moved (m).
(W_TIP_TARGET, W_START_OF_PUSH, W_FREE_AXIS, W_GOAL, W_AIM_OFFSET, W_GRIP_TARGET, W_GRIP_VELOCITY, W_FORCE, W_TORQUE,
 W_ANGLE, W_AIM_NOW, W_MOVED, N_WORK_ROWS) = range(13)  # fmt: skip


@dataclass(frozen=True)
class HandDrillParams:
    """The person drilling, SI units; ``(low, high)`` pairs are uniform draws per episode.

    Attributes:
        hand: the hand's impedance on the Dremel's grip.
        peak_thrust: peak axial push, N (5-15 N: a person feeding a small rotary tool).
        rise_time, hold_time, fall_time: the push's ramp up, hold and ramp down, s.
        standoff: the tip's start of the push above the aim point, m.
        approach_time: duration of the reach to the start of the push, s.
        withdraw_distance: how far the hand snaps back at the slip, m.
        withdraw_time: duration of that withdrawal, s (a startle reaction, ~0.15 s).
        pause_time: pause after the withdrawal before pushing again, s.
        slip_fraction: when the slip happens, as a fraction of the first push (uniform in
            the range).
        tremor_amplitude: tremor of the hand's target per axis, m (0.1-0.2 mm, Elble 1990).
        visual_delay: how long after the mark moves the hand follows it, s (the module
            docstring's sources).
        overshoot_window: time after the slip over which the workpiece's response is
            measured, s.
    """

    hand: HandImpedance = field(default_factory=HandImpedance)
    peak_thrust: tuple[float, float] = (5.0, 15.0)
    rise_time: tuple[float, float] = (1.0, 2.0)
    hold_time: tuple[float, float] = (2.0, 4.0)
    fall_time: tuple[float, float] = (1.0, 2.0)
    standoff: float = 0.005
    approach_time: float = 1.5
    withdraw_distance: float = 0.05
    withdraw_time: float = 0.15
    pause_time: float = 1.0
    slip_fraction: tuple[float, float] = (0.2, 0.7)
    tremor_amplitude: float = 1.5e-4
    overshoot_window: float = 1.5
    visual_delay: tuple[float, float] = (0.12, 0.20)

    def __post_init__(self) -> None:
        for name in ("peak_thrust", "rise_time", "hold_time", "fall_time", "slip_fraction", "visual_delay"):
            low, high = getattr(self, name)
            if not (np.isfinite(low) and np.isfinite(high) and 0.0 < low <= high):
                raise ValueError(f"HandDrillParams.{name} must be a range 0 < low <= high, got {(low, high)}")
        if self.slip_fraction[1] >= 1.0:
            raise ValueError(f"HandDrillParams.slip_fraction must lie inside the push (< 1), got {self.slip_fraction}")
        for name in ("standoff", "approach_time", "withdraw_distance", "withdraw_time", "pause_time", "overshoot_window"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"HandDrillParams.{name} must be > 0, got {value}")
        if not (np.isfinite(self.tremor_amplitude) and self.tremor_amplitude >= 0.0):
            raise ValueError(f"HandDrillParams.tremor_amplitude must be >= 0 m, got {self.tremor_amplitude}")


@kernel
def _enter(state: np.ndarray, phase: int, start: np.ndarray) -> None:
    state[S_PHASE] = phase
    state[S_PHASE_TIME] = 0.0
    state[S_START : S_START + 3] = start


@kernel
def hand_drill_tick(
    params: np.ndarray,
    impedance: np.ndarray,
    plan: np.ndarray,
    state: np.ndarray,
    stats: np.ndarray,
    work: np.ndarray,
    ids: np.ndarray,
    site_xpos: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    xipos: np.ndarray,
    cvel: np.ndarray,
    subtree_com: np.ndarray,
    xfrc: np.ndarray,
) -> None:
    """One tick of the person: the hand's wrench on the Dremel (``xfrc``), the phase, and
    the measurements of the workpiece's response (``work``: scratch rows ``W_*``).
    Allocates nothing."""
    dt = params[P_DT]
    tool, grip_site, tip_site, workpiece = ids[ID_TOOL], ids[ID_GRIP], ids[ID_TIP], ids[ID_WORKPIECE]
    state[S_TIME] += dt
    state[S_PHASE_TIME] += dt
    t, phase = state[S_PHASE_TIME], int(state[S_PHASE])
    aim, axis = state[S_AIM : S_AIM + 3], state[S_AXIS : S_AXIS + 3]
    tip = site_xpos[tip_site]
    tip_target, start_of_push, free_axis, goal = work[W_TIP_TARGET], work[W_START_OF_PUSH], work[W_FREE_AXIS], work[W_GOAL]
    for k in range(3):
        start_of_push[k] = aim[k] - params[P_STANDOFF] * axis[k]
    thrust = 0.0
    free_axis[:] = 0.0
    if phase == REST:
        tip_target[:] = state[S_REST : S_REST + 3]
    elif phase == APPROACH:
        minimum_jerk_into(state[S_START : S_START + 3], start_of_push, t, params[P_APPROACH_TIME], tip_target)
        if t >= params[P_APPROACH_TIME]:
            _enter(state, PUSH, start_of_push)
            offset = work[W_AIM_OFFSET]
            for k in range(3):
                offset[k] = aim[k] - xpos[workpiece, k]
            rotate_back_into(xmat[workpiece].reshape(3, 3), offset, state[S_AIM_LOCAL : S_AIM_LOCAL + 3])
            state[S_PUSH_ORIGIN : S_PUSH_ORIGIN + 3] = aim
    elif phase == PUSH:
        tip_target[:] = start_of_push
        free_axis[:] = axis
        thrust = push_profile(plan[PL_PEAK], plan[PL_RISE], plan[PL_HOLD], plan[PL_FALL], t)
        duration = plan[PL_RISE] + plan[PL_HOLD] + plan[PL_FALL]
        slip = state[S_SLIPPED] == 0.0 and t >= plan[PL_SLIP_AT] * duration
        if slip:
            state[S_SLIPPED] = 1.0
            stats[ST_SLIP_TIME] = state[S_TIME]
        if slip or t >= duration:
            _enter(state, WITHDRAW, tip)
            thrust = 0.0
            free_axis[:] = 0.0
    elif phase == WITHDRAW:
        start = state[S_START : S_START + 3]
        for k in range(3):
            goal[k] = start[k] - params[P_WITHDRAW_DISTANCE] * axis[k]
        minimum_jerk_into(start, goal, t, params[P_WITHDRAW_TIME], tip_target)
        if t >= params[P_WITHDRAW_TIME] + params[P_PAUSE_TIME]:
            _enter(state, APPROACH, tip_target)
    else:  # RETURN: straight out along the axis, then back to rest
        start = state[S_START : S_START + 3]
        for k in range(3):
            goal[k] = start[k] - params[P_WITHDRAW_DISTANCE] * axis[k]
        if t < params[P_APPROACH_TIME]:
            minimum_jerk_into(start, goal, t, params[P_APPROACH_TIME], tip_target)
        else:
            minimum_jerk_into(goal, state[S_REST : S_REST + 3], t - params[P_APPROACH_TIME], params[P_APPROACH_TIME], tip_target)
        if t >= 2.0 * params[P_APPROACH_TIME]:
            _enter(state, REST, tip_target)
    # tremor of the hand's target
    amplitude = params[P_TREMOR_AMPLITUDE] * state[S_TREMOR_SCALE]
    for k in range(3):
        tip_target[k] += amplitude * np.sin(2.0 * np.pi * plan[PL_FREQUENCY + k] * state[S_TIME] + plan[PL_PHASE + k])
    # the hand holds the grip: its target is the tip's, moved back along the tool axis
    R_target = state[S_ROTATION : S_ROTATION + 9].reshape(3, 3)
    grip_target, v_grip, force, torque = work[W_GRIP_TARGET], work[W_GRIP_VELOCITY], work[W_FORCE], work[W_TORQUE]
    for k in range(3):
        grip_target[k] = tip_target[k] - params[P_GRIP_TO_TIP] * R_target[k, 2]
    grip = site_xpos[grip_site]
    point_velocity_into(cvel, subtree_com, tool, tool, grip, v_grip)
    hand_wrench_into(
        impedance, grip_target, R_target, grip, xmat[tool].reshape(3, 3), v_grip, cvel[tool, 0:3], free_axis, force, torque, work[W_ANGLE]
    )  # fmt: skip
    for k in range(3):
        force[k] += thrust * axis[k]
    add_force_at_point(xfrc, xipos, tool, force, grip)
    for k in range(3):
        xfrc[tool, 3 + k] += torque[k]
        xfrc[tool, k] -= params[P_TOOL_WEIGHT_X + k]  # the hand carries the tool's weight
        state[S_HAND_FORCE + k] = force[k] - params[P_TOOL_WEIGHT_X + k]
    # measurements
    stats[ST_WORK] += dt * (dot(force, v_grip) + dot(torque, cvel[tool, 0:3]))
    if thrust > 0.0:
        stats[ST_THRUST_SUM] += thrust
        stats[ST_PUSH_TICKS] += 1.0
        stats[ST_THRUST_PEAK] = max(stats[ST_THRUST_PEAK], thrust)
    aim_now, moved = work[W_AIM_NOW], work[W_MOVED]
    rotate_into(xmat[workpiece].reshape(3, 3), state[S_AIM_LOCAL : S_AIM_LOCAL + 3], aim_now)
    for k in range(3):
        moved[k] = xpos[workpiece, k] + aim_now[k] - state[S_PUSH_ORIGIN + k]
    if int(state[S_PHASE]) == PUSH:
        stats[ST_PUSH_DISPLACEMENT] = max(stats[ST_PUSH_DISPLACEMENT], np.sqrt(dot(moved, moved)))
    if stats[ST_SLIP_TIME] >= 0.0 and state[S_TIME] - stats[ST_SLIP_TIME] <= params[P_OVERSHOOT_WINDOW]:
        v = cvel[workpiece, 3:6]
        stats[ST_SLIP_PEAK_SPEED] = max(stats[ST_SLIP_PEAK_SPEED], np.sqrt(dot(v, v)))
        stats[ST_SLIP_RISE] = max(stats[ST_SLIP_RISE], -dot(moved, axis))


class HandHeldDrill:
    """The drilling person as a tick model (see the module docstring).

    Args:
        model, data: the compiled scene and its data.
        params: the person's parameters.
        tool_body: the Dremel's (free) body id.
        grip_site, tip_site: sites at the Dremel's grip and at its bit tip (z along the bit).
        workpiece_body: the held workpiece's body id.
        rest: where the person holds the tip while not drilling, world, m.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        *,
        params: HandDrillParams,
        tool_body: int,
        grip_site: int,
        tip_site: int,
        workpiece_body: int,
        rest: np.ndarray,
    ) -> None:
        self.model, self.data, self.params = model, data, params
        self._ids = np.array([tool_body, grip_site, tip_site, workpiece_body], dtype=np.int64)
        mujoco.mj_kinematics(model, data)
        grip_to_tip = float(np.linalg.norm(data.site_xpos[tip_site] - data.site_xpos[grip_site]))
        weight = float(model.body_subtreemass[tool_body]) * model.opt.gravity
        self._params = np.zeros(N_PARAMS)
        p = self._params
        p[P_STANDOFF], p[P_APPROACH_TIME] = params.standoff, params.approach_time
        p[P_WITHDRAW_DISTANCE], p[P_WITHDRAW_TIME], p[P_PAUSE_TIME] = params.withdraw_distance, params.withdraw_time, params.pause_time
        p[P_TREMOR_AMPLITUDE], p[P_GRIP_TO_TIP], p[P_DT] = params.tremor_amplitude, grip_to_tip, model.opt.timestep
        p[P_TOOL_WEIGHT_X : P_TOOL_WEIGHT_Z + 1] = weight
        p[P_OVERSHOOT_WINDOW] = params.overshoot_window
        self._impedance = params.hand.packed()
        self._plan = np.zeros(N_PLAN)
        self._state = np.zeros(N_STATE)
        self._stats = np.zeros(N_STATS)
        self._work = np.zeros((N_WORK_ROWS, 3))
        self._rest = np.asarray(rest, dtype=np.float64).copy()
        self.spindle_on = False
        self._visual_delay = 0.0  # s, drawn per episode
        self._seen: list[tuple[float, np.ndarray]] = []  # (time (s), the mark then (world, m)), oldest first

    def reset(self, np_random: np.random.Generator, down: np.ndarray) -> None:
        """A new episode: the person at rest holding the tool with rotation ``down`` (its z
        axis along the bit); the episode's thrust profile, slip and tremor are drawn."""
        p, plan = self.params, self._plan
        plan[PL_PEAK] = np_random.uniform(*p.peak_thrust)
        plan[PL_RISE], plan[PL_HOLD], plan[PL_FALL] = (np_random.uniform(*r) for r in (p.rise_time, p.hold_time, p.fall_time))
        plan[PL_SLIP_AT] = np_random.uniform(*p.slip_fraction)
        plan[PL_FREQUENCY : PL_FREQUENCY + 3] = np_random.uniform(*TREMOR_BAND, size=3)
        plan[PL_PHASE : PL_PHASE + 3] = np_random.uniform(0.0, 2.0 * np.pi, size=3)
        self._state[:] = 0.0
        self._state[S_REST : S_REST + 3] = self._rest
        self._state[S_ROTATION : S_ROTATION + 9] = np.asarray(down, dtype=np.float64).ravel()
        self._state[S_TREMOR_SCALE] = 1.0
        self._stats[:] = 0.0
        self._stats[ST_SLIP_TIME] = -1.0
        self.spindle_on = False
        self._visual_delay = float(np_random.uniform(*p.visual_delay))
        self._seen = []

    @property
    def phase(self) -> str:
        return PHASES[int(self._state[S_PHASE])]

    @property
    def slipped(self) -> bool:
        return bool(self._state[S_SLIPPED])

    def engage(self, aim: np.ndarray, axis: np.ndarray, rotation: np.ndarray) -> None:
        """Start drilling at world point ``aim`` along unit ``axis``, the tool held with
        ``rotation`` (its z axis along ``axis``). Ignored unless at rest."""
        if self.phase != "rest":
            return
        self._state[S_AIM : S_AIM + 3] = aim
        self._state[S_AXIS : S_AXIS + 3] = axis / np.linalg.norm(axis)
        self._state[S_ROTATION : S_ROTATION + 9] = np.asarray(rotation, dtype=np.float64).ravel()
        self._state[S_PHASE], self._state[S_PHASE_TIME] = APPROACH, 0.0
        self._state[S_START : S_START + 3] = self.data.site_xpos[self._ids[ID_TIP]]
        self.spindle_on = True
        self._seen = [(float(self.data.time), np.array(aim, dtype=np.float64))]

    def aim(self, aim: np.ndarray) -> None:
        """The mark is at ``aim`` now (world, m): the hand follows where it was
        ``visual_delay`` ago (linear between the moments it was seen), while approaching
        and pushing (the person watches the workpiece)."""
        if self.phase not in ("approach", "push"):
            return
        now = float(self.data.time)
        self._seen.append((now, np.array(aim, dtype=np.float64)))
        seen_at = now - self._visual_delay
        while len(self._seen) > 2 and self._seen[1][0] <= seen_at:
            self._seen.pop(0)
        (t0, a0), (t1, a1) = self._seen[0], self._seen[1]
        weight = min(1.0, max(0.0, (seen_at - t0) / (t1 - t0))) if t1 > t0 else 1.0
        self._state[S_AIM : S_AIM + 3] = a0 + weight * (a1 - a0)

    def finish(self) -> None:
        """The hole is done: withdraw to the rest pose, spindle off."""
        if self.phase not in ("rest", "return"):
            self._state[S_PHASE], self._state[S_PHASE_TIME] = RETURN, 0.0
            self._state[S_START : S_START + 3] = self.data.site_xpos[self._ids[ID_TIP]]
        self.spindle_on = False

    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None:
        """Draw this step's tremor amplitude (a person's tremor waxes and wanes)."""
        self._state[S_TREMOR_SCALE] = abs(1.0 + 0.3 * np_random.standard_normal())

    def tick_call(self) -> KernelCall:
        d = self.data
        arguments = (self._params, self._impedance, self._plan, self._state, self._stats, self._work, self._ids,
                     d.site_xpos, d.xpos, d.xmat, d.xipos, d.cvel, d.subtree_com, d.xfrc_applied)  # fmt: skip
        return KernelCall(hand_drill_tick, arguments)

    def snapshot(self) -> tuple[Any, ...]:
        seen = [(t, a.copy()) for t, a in self._seen]
        return self._plan.copy(), self._state.copy(), self._stats.copy(), self.spindle_on, self._visual_delay, seen

    def restore(self, snapshot: tuple[Any, ...]) -> None:
        plan, state, stats, spindle, visual_delay, seen = snapshot
        self._plan[:], self._state[:], self._stats[:] = plan, state, stats
        self.spindle_on = bool(spindle)
        self._visual_delay = float(visual_delay)
        self._seen = [(t, a.copy()) for t, a in seen]

    def hand(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the person's hand is (the Dremel's grip, world, m) and the force it applied
        there in the last tick (world, N), for the viewer."""
        return self.data.site_xpos[self._ids[ID_GRIP]].copy(), self._state[S_HAND_FORCE : S_HAND_FORCE + 3].copy()

    def info(self) -> dict[str, Any]:
        """The person's push and the workpiece's response so far (SI)."""
        s = self._stats
        return {
            "phase": self.phase,
            "mean_thrust": float(s[ST_THRUST_SUM] / max(s[ST_PUSH_TICKS], 1.0)),
            "peak_thrust": float(s[ST_THRUST_PEAK]),
            "hand_work": float(s[ST_WORK]),
            "push_displacement": float(s[ST_PUSH_DISPLACEMENT]),
            "slip_time": float(s[ST_SLIP_TIME]),
            "slip_peak_speed": float(s[ST_SLIP_PEAK_SPEED]),
            "slip_rise": float(s[ST_SLIP_RISE]),
        }
