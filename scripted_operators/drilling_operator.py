"""A GUI-style drilling operator for the drilling envs (the paper's Exp. 1-4 command).

For each target it reads from the observation (the same one a learned policy gets):

1. *approach*: the drill set-point ``approach_height`` above the target on the drilling
   axis, bit aligned with the axis, spindle off; the pad arm presses its pad
   ``press_depth`` into the workpiece at the securing point (with ``fixture="clamp"`` it
   stays where it is);
2. *descend*: once the tip has settled within ``settle_tolerance`` of the approach point,
   the spindle starts and the set-point moves along the axis at ``descent_speed`` down to
   ``command_depth`` below the face, where it stays (*hold*) until the hole is as deep as
   the target asks or ``hold_time`` has passed;
3. *retract*: back to the approach point; the spindle stops once the bit is out; then the
   next target.

The command is the same for every controller and material: no per-controller tuning.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from controllers.so3 import rotvec_to_matrix
from controllers.validation import require_positive
from scripted_operators.view import operator_view
from telecoop_envs.core.observations import Observation
from telecoop_envs.tasks.drilling import DrillingFacts
from telecoop_envs.teleop.operator_view import OperatorView

PHASES = ("approach", "descend", "hold", "retract")
PAD_SETTLE_TOLERANCE = 0.005  # m: the pad is over its point and may press


@dataclass(frozen=True)
class DrillingCommand:
    """The operator's command, SI units.

    Attributes:
        approach_height: start of the descent above the face, m.
        command_depth: set-point depth below the face at the end of the descent, m. The
            default, 6 cm, lies 1 cm past the FIC's saturation boundary x_b = 5 cm: the
            largest push the FIC allows (F_max) while the bit stalls at the face; the IC
            gets the same set-point (K_zeta x 6 cm = 6 N). ``benchmarks.drilling_exp1``
            sweeps 3-7 cm.
        descent_speed: set-point speed along the axis during the descent, m/s.
        hold_time: longest hold at the command depth, s.
        press_depth: pad set-point below the face at the securing point, m.
        settle_tolerance: tip distance to the approach point that starts the descent, m.
        settle_time: least time spent approaching (lets the pad load the workpiece), s.
        aim_gain: the operator's visual correction of the bit's aim, 1/s: while it
            approaches and descends, the set-point moves across the axis by ``aim_gain``
            times the tip's offset from the target's axis, per second (an integral
            correction, capped at ``aim_limit``), as an operator who watches the tip
            against the mark corrects where the arm's joint friction leaves it. 0 (the
            default, the paper's Exp. 1-4 command): the set-point goes where the mark is.
        aim_limit: the largest correction across the axis, m.
    """

    approach_height: float = 0.03
    command_depth: float = 0.06
    descent_speed: float = 0.02
    hold_time: float = 6.0
    press_depth: float = 0.03
    settle_tolerance: float = 0.001
    settle_time: float = 1.5
    aim_gain: float = 0.0
    aim_limit: float = 0.005

    def __post_init__(self) -> None:
        require_positive(self, ("approach_height", "command_depth", "descent_speed", "hold_time", "settle_tolerance", "aim_limit"))
        require_positive(self, ("press_depth", "settle_time", "aim_gain"), allow_zero=True)


def drilling_view(env: gym.Env) -> tuple[OperatorView, DrillingFacts]:
    """The operator's view of a drilling env, and the task's facts in it."""
    view = operator_view(env)
    if not isinstance(view.task, DrillingFacts):
        raise TypeError(f"a drilling operator drives a DrillingEnv, got {type(env.unwrapped).__name__}")
    return view, view.task


class DrillingOperator:
    """Scripted drilling operator: ``act(observation) -> action``; call ``reset()`` per episode."""

    def __init__(self, env: gym.Env, command: DrillingCommand | None = None) -> None:
        view, facts = drilling_view(env)
        if view.haptic is not None:
            raise TypeError("DrillingOperator sends via-points to both arms; use HapticDrillingOperator in haptic mode")
        self.command = DrillingCommand() if command is None else command
        self._layout = view.observation_layout
        self._action_map = view.action_map
        self._nominal = view.nominal_rotations
        self._dt = view.step_time
        self._drill_arm = facts.drill_arm
        self.pad = PadSecuring(view, facts, self.command)
        self.reset()

    def reset(self) -> None:
        self.phase = "approach"
        self._phase_time = 0.0
        self._descended = 0.0
        self._targets_left = -1.0
        self._aim_correction = np.zeros(3)
        self.pad.reset()

    def _enter(self, phase: str) -> None:
        self.phase = phase
        self._phase_time = 0.0

    def _aim(self, tip: np.ndarray, target: np.ndarray, axis: np.ndarray) -> np.ndarray:
        """The set-point's correction across the axis (m): the integral of ``aim_gain``
        times the tip's offset from the target's axis, while approaching and descending;
        held from the hold on."""
        c = self.command
        if c.aim_gain > 0.0 and self.phase in ("approach", "descend", "hold"):
            offset = target - tip
            offset -= (offset @ axis) * axis
            self._aim_correction = self._aim_correction + c.aim_gain * self._dt * offset
            size = float(np.linalg.norm(self._aim_correction))
            if size > c.aim_limit:
                self._aim_correction *= c.aim_limit / size
        return self._aim_correction

    def act(self, observation: Observation) -> np.ndarray:
        get = self._layout.get
        c = self.command
        target = get(observation, "target_pos")
        axis = get(observation, "target_axis")
        tip = get(observation, "left/tcp_pos")
        targets_left = float(get(observation, "targets_left")[0])
        if targets_left != self._targets_left:  # a new target: start over
            self._targets_left = targets_left
            self._aim_correction = np.zeros(3)
            self._enter("approach")
        self._phase_time += self._dt
        approach = target - axis * c.approach_height
        face_height = float(-(tip - target) @ axis)  # tip height above the face along -axis, m
        spindle = -1.0
        if self.phase == "approach":
            setpoint = approach
            if self._phase_time >= c.settle_time and np.linalg.norm(tip - approach) < c.settle_tolerance:
                self._descended = 0.0
                self._enter("descend")
        if self.phase == "descend":
            spindle = 1.0
            self._descended = min(self._descended + c.descent_speed * self._dt, c.approach_height + c.command_depth)
            setpoint = approach + axis * self._descended
            if self._descended >= c.approach_height + c.command_depth:
                self._enter("hold")
        if self.phase == "hold":
            spindle = 1.0
            setpoint = target + axis * c.command_depth
            depth_reached = float(get(observation, "hole_depth")[0]) >= float(get(observation, "target_depth")[0])
            if depth_reached or self._phase_time >= c.hold_time:
                self._enter("retract")
        if self.phase == "retract":
            setpoint = approach
            spindle = 1.0 if face_height < 0.0 else -1.0
        if self.phase != "retract":
            setpoint = setpoint + self._aim(tip, target, axis)
        pad_position, pad_rotation = self.pad.setpoint(observation)
        positions = np.stack([setpoint, pad_position])
        rotations = np.stack([_rotation_with_z(axis, self._nominal[self._drill_arm]), pad_rotation])
        tools = np.array([spindle, 0.0])
        goal_pos = np.stack([get(observation, f"{arm}/setpoint_pos") for arm in ("left", "right")])
        goal_rot = np.stack(
            [rotvec_to_matrix(get(observation, f"{arm}/setpoint_rot")) @ self._nominal[i] for i, arm in enumerate(("left", "right"))]
        )
        return self._action_map.encode(positions, rotations, tools, goal_pos, goal_rot)


class PadSecuring:
    """The pad arm's part of a drilling command: the pad first goes ``approach_height``
    above the securing point, then presses ``press_depth`` into it. The point is chosen
    once per episode, from where the workpiece was first seen: a set-point that followed
    the workpiece would drag it along with any lateral error of the pad. With a clamp the
    pad arm holds still."""

    def __init__(self, view: OperatorView, facts: DrillingFacts, command: DrillingCommand) -> None:
        self._layout = view.observation_layout
        self._nominal = view.nominal_rotations[facts.secure_arm]
        self._top_height = facts.top_face_height
        self._secure_point = facts.secure_point
        self._secure = facts.fixture == "pad"
        self._command = command
        self.reset()

    def reset(self) -> None:
        self._point: tuple[np.ndarray, np.ndarray] | None = None
        self._pressing = False

    def setpoint(self, observation: Observation) -> tuple[np.ndarray, np.ndarray]:
        """The pad arm's set-point (position m, rotation matrix), world frame."""
        get = self._layout.get
        if not self._secure:
            return get(observation, "right/setpoint_pos").copy(), rotvec_to_matrix(get(observation, "right/setpoint_rot")) @ self._nominal
        if self._point is None:
            R = rotvec_to_matrix(get(observation, "workpiece_rot"))
            point = get(observation, "workpiece_pos") + R @ np.array([self._secure_point[0], self._secure_point[1], self._top_height])
            self._point = (point, -R[:, 2])
        point, axis = self._point
        rotation = _rotation_with_z(axis, self._nominal)
        above = point - axis * self._command.approach_height
        if not self._pressing and np.linalg.norm(get(observation, "right/tcp_pos") - above) < PAD_SETTLE_TOLERANCE:
            self._pressing = True
        return (point + axis * self._command.press_depth if self._pressing else above), rotation


def _rotation_with_z(direction: np.ndarray, nominal: np.ndarray) -> np.ndarray:
    """The nominal tool rotation turned (shortest arc) so that its z axis points along ``direction``."""
    z = nominal[:, 2]
    d = direction / np.linalg.norm(direction)
    axis = np.cross(z, d)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return nominal.copy()
    angle = np.arctan2(s, float(z @ d))
    return rotvec_to_matrix(axis / s * angle) @ nominal
